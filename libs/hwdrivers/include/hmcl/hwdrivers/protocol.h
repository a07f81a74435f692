// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <variant>
#include <vector>

/** The live wire protocol between a robot and haptic-mcl (doc/protocol.md): UDP datagrams,
 *  little-endian, one message per datagram, version 1. The byte layout below is the
 *  contract; doc/hmcl_protocol.py is the reference implementation in Python and a test
 *  holds the two byte-identical.
 *
 *  Header (32 bytes):
 *    0  u8[4]  magic 'H' 'M' 'C' 'L'
 *    4  u8     version (1)
 *    5  u8     type: 1 STATE, 2 MOCAP, 3 POSE
 *    6  u16    reserved (0; ignored when read)
 *    8  u32    stream id: drawn at random when the sender starts (a new id = a restart)
 *   12  u32    sequence number: per stream, from 0, +1 per datagram of any type
 *   16  i64    stamp [ns] on the sender's clock, in [0, 2^62)
 *   24  u32    payload length in bytes (STATE 404, MOCAP 56, POSE 256)
 *   28  u32    CRC-32 (zlib's: ISO-HDLC, reflected, init and xorout 0xFFFFFFFF) of bytes
 *              0..27 followed by the payload
 *
 *  A pose (56 bytes): f64 x, y, z [m]; f64 qw, qx, qy, qz (unit quaternion, base to world).
 *  A covariance (168 bytes): the 21 f64 of the upper triangle of a 6x6 matrix, row by row
 *  ((0,0) (0,1) .. (0,5) (1,1) .. (5,5)).
 *
 *  STATE payload (404 bytes), the robot's state at its control rate:
 *    0   pose   odometry pose (the robot's own leg-inertial estimate) in its odometry frame
 *   56   u8     flags: bit 0 = the covariance below is valid
 *   57   u8[3]  reserved
 *   60   cov    covariance of the odometry pose as a right perturbation in the tangent space
 *               (x, y, z, rx, ry, rz) [m^2, m rad, rad^2]: T_true = T * Exp(e), e ~ N(0, cov)
 *  228   foot[4] in the order LF, RF, LH, RH, 44 bytes each:
 *          0  f32[3] contact point (sole) in the base frame [m], from forward kinematics
 *         12  u8     contact: 0 none, 1 standing, 2 probe, 255 unknown (not estimated)
 *         13  u8     1 if the F/T sample below is valid (the foot has a sensor), else 0
 *         14  u8[2]  reserved
 *         16  f32    normal force [N]
 *         20  f32[6] F/T sample Fx Fy Fz [N] Tx Ty Tz [N m], sensor frame (z up the sole)
 *
 *  MOCAP payload (56 bytes): pose, the ground-truth base pose in the map frame (lab only).
 *
 *  POSE payload (256 bytes), the localizer's reply per step:
 *    0   u32    step index (0 = the first step)
 *    4   u32    flags: bit 0 z-only estimate (paper Sec. 5.1), bit 1 resampled this step
 *    8   i64    stamp [ns] of the step it answers, on the robot's clock: the STATE at which
 *               the step was taken (its touchdown's onset + settle_s), in [0, 2^62)
 *   16   pose   estimated base pose in the map frame
 *   72   cov    the particles' weighted variances on the diagonal: x, y, z [m^2], rx, ry 0
 *               (roll and pitch are marginalized per particle), rz the yaw's circular
 *               variance [rad^2]; off-diagonal entries 0
 *  240   f32    particle spread sqrt((var_x + var_y) / 2) [m]
 *  244   f32    normalized effective sample size before resampling, (0, 1]
 *  248   u8[8]  reserved
 */
namespace hmcl::hwdrivers::protocol
{
constexpr std::array<uint8_t, 4> kMagic = {'H', 'M', 'C', 'L'};
constexpr uint8_t kVersion = 1;
constexpr std::size_t kHeaderSize = 32;
constexpr std::size_t kStatePayload = 404;
constexpr std::size_t kMocapPayload = 56;
constexpr std::size_t kPosePayload = 256;
constexpr std::size_t kMaxDatagram = kHeaderSize + kStatePayload;

enum class MsgType : uint8_t
{
  State = 1,
  Mocap = 2,
  Pose = 3
};

enum class Contact : uint8_t
{
  None = 0,
  Standing = 1,
  Probe = 2,
  Unknown = 255
};

struct Header
{
  MsgType type = MsgType::State;
  uint32_t stream_id = 0;
  uint32_t seq = 0;
  int64_t stamp_ns = 0;
};

/** Position and unit quaternion (w, x, y, z). */
struct Pose7
{
  double x = 0, y = 0, z = 0;
  double qw = 1, qx = 0, qy = 0, qz = 0;
};

/** Upper triangle of a symmetric 6x6 matrix, row by row. */
using Cov21 = std::array<double, 21>;

struct FootSample
{
  std::array<float, 3> position{0, 0, 0};
  Contact contact = Contact::None;
  bool ft_valid = false;
  float normal_force = 0;
  std::array<float, 6> ft{0, 0, 0, 0, 0, 0};
};

struct StateMsg
{
  Pose7 pose;
  bool has_cov = false;
  Cov21 cov{};
  std::array<FootSample, 4> feet{};
};

struct MocapMsg
{
  Pose7 pose;
};

struct PoseMsg
{
  uint32_t step = 0;
  uint32_t flags = 0;  ///< bit 0 z-only, bit 1 resampled
  int64_t touchdown_stamp_ns = 0;
  Pose7 pose;
  Cov21 cov{};
  float std_xy = 0;
  float ess = 0;
};

struct Message
{
  Header header;
  std::variant<StateMsg, MocapMsg, PoseMsg> body;
};

/** Why a datagram was refused, in the order the decoder checks. */
enum class DecodeError : uint8_t
{
  None = 0,
  BadMagic,   ///< shorter than 4 bytes or not 'HMCL'
  Truncated,  ///< magic right, shorter than the header or than header + payload length
  BadVersion,
  BadType,
  BadLength,  ///< payload length is not the size of the type's payload
  Oversized,  ///< longer than header + payload length
  BadCrc,
  BadValue  ///< a NaN/inf, a quaternion not of unit norm (1e-3), a bad enum value, a stamp
            ///< outside [0, 2^62)
};
constexpr std::size_t kNumDecodeErrors = 9;

/** "none", "bad_magic", "truncated", "bad_version", "bad_type", "bad_length", "oversized",
 *  "bad_crc", "bad_value". */
const char* errorName(DecodeError e);

/** The datagram of a message (header, payload, CRC). */
std::vector<uint8_t> encode(const Message& m);

/** Decodes one datagram; on error returns why (and a human-readable detail) and leaves
 *  `out` unspecified. Never throws, never reads past `n`. */
DecodeError decode(const uint8_t* data, std::size_t n, Message& out, std::string* detail = nullptr);

/** CRC-32 of the protocol (zlib's crc32). */
uint32_t crc32(const uint8_t* data, std::size_t n, uint32_t crc = 0);

/** The description line of a message used by the protocol's cross-language test
 *  (doc/protocol.md, "Test vectors"): space-separated key=value, floats as C99 hex floats. */
std::string describe(const Message& m);
/** Parses a description line; throws std::runtime_error naming the key on bad input. */
Message parseDescription(const std::string& line);

}  // namespace hmcl::hwdrivers::protocol
