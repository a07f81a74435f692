// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

struct sockaddr_in;

namespace hmcl::hwdrivers
{
/** An IPv4 endpoint parsed from "HOST:PORT" (HOST a dotted address or a name). */
struct Endpoint
{
  std::string host;
  uint16_t port = 0;
  /** Throws std::runtime_error "<what>: 'S' is not HOST:PORT" / "cannot resolve". */
  static Endpoint parse(const std::string& s, const std::string& what);
  std::string str() const { return host + ":" + std::to_string(port); }
};

/** A UDP socket (POSIX; MRPT has TCP sockets only). Move-only. */
class UdpSocket
{
 public:
  UdpSocket() = default;
  ~UdpSocket();
  UdpSocket(UdpSocket&& o) noexcept;
  UdpSocket& operator=(UdpSocket&& o) noexcept;
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  /** A socket bound to `ep` (port 0: any free port), with a large receive buffer. */
  static UdpSocket bind(const Endpoint& ep);
  /** An unbound socket for sending. */
  static UdpSocket sender();

  /** The port the socket is bound to. */
  uint16_t localPort() const;
  /** Waits up to `timeoutMs` for a datagram; returns its size (the whole datagram, even if
   *  larger than `cap`: then only `cap` bytes are stored), or -1 on timeout. */
  long receive(uint8_t* buf, std::size_t cap, int timeoutMs);
  /** Sends one datagram; returns false (and keeps going) if the kernel refused it. */
  bool sendTo(const Endpoint& to, const uint8_t* data, std::size_t n);
  bool isOpen() const { return m_fd >= 0; }

 private:
  int m_fd = -1;
  std::string m_cachedHost;
  uint16_t m_cachedPort = 0;
  uint32_t m_cachedAddr = 0;
};
}  // namespace hmcl::hwdrivers
