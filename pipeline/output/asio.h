// The Boost.Asio headers the grid stream and the pose input use. GCC 12 at -O2/-O3 reports a "potential null
// pointer dereference" inside Asio's scheduler (scheduler.ipp, thread_info) once it is inlined into our code; the
// warning is about Boost's code, not ours, so it is silenced for these headers only.
#pragma once

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnull-dereference"
#endif
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/address_v4.hpp>
#include <boost/asio/ip/multicast.hpp>
#include <boost/asio/ip/udp.hpp>
#include <boost/asio/socket_base.hpp>
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
