// SPDX-License-Identifier: BSD-3-Clause
#include <arpa/inet.h>
#include <hmcl/common/ini.h>
#include <hmcl/hwdrivers/UdpSocket.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace hmcl::hwdrivers
{
namespace
{
uint32_t resolve(const std::string& host)
{
  in_addr a{};
  if (host.empty() || host == "*") return htonl(INADDR_ANY);
  if (inet_pton(AF_INET, host.c_str(), &a) == 1) return a.s_addr;
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* res = nullptr;
  if (getaddrinfo(host.c_str(), nullptr, &hints, &res) != 0 || !res)
    throw std::runtime_error("cannot resolve host '" + host + "'");
  const uint32_t v = reinterpret_cast<sockaddr_in*>(res->ai_addr)->sin_addr.s_addr;
  freeaddrinfo(res);
  return v;
}
}  // namespace

Endpoint Endpoint::parse(const std::string& s, const std::string& what)
{
  const auto c = s.rfind(':');
  if (c == std::string::npos || c + 1 >= s.size())
    throw std::runtime_error(what + ": '" + s + "' is not HOST:PORT");
  Endpoint e;
  e.host = s.substr(0, c);
  const std::string p = s.substr(c + 1);
  const auto v = hmcl::common::parseInteger(p, 0, 65535);
  if (!v) throw std::runtime_error(what + ": '" + p + "' is not a port number (0-65535)");
  e.port = uint16_t(*v);
  resolve(e.host);  // fail early on a bad name
  return e;
}

UdpSocket::~UdpSocket()
{
  if (m_fd >= 0) ::close(m_fd);
}

UdpSocket::UdpSocket(UdpSocket&& o) noexcept
{
  *this = std::move(o);
}

UdpSocket& UdpSocket::operator=(UdpSocket&& o) noexcept
{
  if (this != &o)
  {
    if (m_fd >= 0) ::close(m_fd);
    m_fd = o.m_fd;
    o.m_fd = -1;
    m_cachedHost = std::move(o.m_cachedHost);
    m_cachedPort = o.m_cachedPort;
    m_cachedAddr = o.m_cachedAddr;
  }
  return *this;
}

UdpSocket UdpSocket::sender()
{
  UdpSocket s;
  s.m_fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  if (s.m_fd < 0) throw std::runtime_error(std::string("socket(): ") + std::strerror(errno));
  return s;
}

UdpSocket UdpSocket::bind(const Endpoint& ep)
{
  UdpSocket s = sender();
  const int buf = 8 << 20;  // the kernel caps it at net.core.rmem_max
  ::setsockopt(s.m_fd, SOL_SOCKET, SO_RCVBUF, &buf, sizeof buf);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(ep.port);
  a.sin_addr.s_addr = resolve(ep.host);
  if (::bind(s.m_fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0)
    throw std::runtime_error("cannot listen on " + ep.str() + ": " + std::strerror(errno));
  return s;
}

uint16_t UdpSocket::localPort() const
{
  sockaddr_in a{};
  socklen_t len = sizeof a;
  if (::getsockname(m_fd, reinterpret_cast<sockaddr*>(&a), &len) != 0) return 0;
  return ntohs(a.sin_port);
}

long UdpSocket::receive(uint8_t* buf, std::size_t cap, int timeoutMs)
{
  pollfd p{m_fd, POLLIN, 0};
  const int r = ::poll(&p, 1, timeoutMs);
  if (r <= 0) return -1;
  // MSG_TRUNC: the return value is the datagram's real length
  const ssize_t n = ::recv(m_fd, buf, cap, MSG_TRUNC);
  return n < 0 ? -1 : long(n);
}

bool UdpSocket::sendTo(const Endpoint& to, const uint8_t* data, std::size_t n)
{
  if (to.host != m_cachedHost || to.port != m_cachedPort || m_cachedAddr == 0)
  {
    m_cachedAddr = resolve(to.host);
    m_cachedHost = to.host;
    m_cachedPort = to.port;
  }
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(to.port);
  a.sin_addr.s_addr = m_cachedAddr;
  return ::sendto(m_fd, data, n, 0, reinterpret_cast<sockaddr*>(&a), sizeof a) == ssize_t(n);
}
}  // namespace hmcl::hwdrivers
