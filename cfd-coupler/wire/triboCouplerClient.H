/* triboCouplerClient.H - the client side of the tribocoupler protocol, shared
 * by the LIGGGHTS fix cfd/coupling (liggghts-plugin/src/fix_cfd_coupling.cpp)
 * and the triboGasFoam solver hook; both include it from cfd-coupler/wire/,
 * beside the message layout (tribo_wire.h, generated from wire.toml).  Plain C++11, no
 * OpenFOAM or LIGGGHTS dependency.
 *
 * ZeroMQ (libzmq5) is loaded at run time with dlopen, so neither build needs
 * the libzmq headers or a link flag; the few ABI constants below are those of
 * zmq.h (stable since libzmq 4.0).  One DEALER socket per rank talks to the
 * coupler's ROUTER; messages are multipart: a JSON header frame, then raw
 * little-endian arrays.  Every receive has a deadline, and a socket monitor
 * reports a closed connection to the coupler at once. */
#ifndef TRIBO_COUPLER_CLIENT_H
#define TRIBO_COUPLER_CLIENT_H

#include <dlfcn.h>
#include <sys/time.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "tribo_wire.h"

namespace tribocoupler {

const int kProtocol = tribowire::kProtocol;

namespace zabi {  // from zmq.h (libzmq 4.3)
const int DEALER = 5, PAIR = 0, ROUTER = 6;
const int LINGER = 17, RCVMORE = 13, MAXMSGSIZE = 22, IMMEDIATE = 39, LAST_ENDPOINT = 32;
const int DONTWAIT = 1, SNDMORE = 2;
const short POLLIN = 1;
const int EVENT_CONNECTED = 0x0001, EVENT_DISCONNECTED = 0x0200;
struct msg_t { unsigned char _[64] __attribute__((aligned(sizeof(void *)))); };
struct pollitem_t { void *socket; int fd; short events; short revents; };
}  // namespace zabi

struct Api {
  void *h = nullptr;
  void *(*ctx_new)() = nullptr;
  int (*ctx_term)(void *) = nullptr;
  void *(*socket)(void *, int) = nullptr;
  int (*close)(void *) = nullptr;
  int (*setsockopt)(void *, int, const void *, size_t) = nullptr;
  int (*connect)(void *, const char *) = nullptr;
  int (*bind)(void *, const char *) = nullptr;
  int (*getsockopt)(void *, int, void *, size_t *) = nullptr;
  int (*send)(void *, const void *, size_t, int) = nullptr;
  int (*msg_init)(zabi::msg_t *) = nullptr;
  int (*msg_recv)(zabi::msg_t *, void *, int) = nullptr;
  void *(*msg_data)(zabi::msg_t *) = nullptr;
  size_t (*msg_size)(const zabi::msg_t *) = nullptr;
  int (*msg_more)(const zabi::msg_t *) = nullptr;
  int (*msg_close)(zabi::msg_t *) = nullptr;
  int (*poll)(zabi::pollitem_t *, int, long) = nullptr;
  int (*socket_monitor)(void *, const char *, int) = nullptr;
  int (*errno_)() = nullptr;
  const char *(*strerror)(int) = nullptr;

  bool load(std::string &err) {
    if (h) return true;
    const char *names[] = {"libzmq.so.5", "libzmq.so", nullptr};
    for (int i = 0; names[i] && !h; ++i) h = dlopen(names[i], RTLD_NOW | RTLD_LOCAL);
    if (!h) {
      err = std::string("cannot load ZeroMQ (libzmq.so.5; Debian package libzmq5): ") + dlerror();
      return false;
    }
#define TRIBO_SYM(field, name)                                        \
  *reinterpret_cast<void **>(&field) = dlsym(h, name);                                \
  if (!field) {                                                       \
    err = std::string("libzmq lacks ") + name;                        \
    return false;                                                     \
  }
    TRIBO_SYM(ctx_new, "zmq_ctx_new") TRIBO_SYM(ctx_term, "zmq_ctx_term")
    TRIBO_SYM(socket, "zmq_socket") TRIBO_SYM(close, "zmq_close")
    TRIBO_SYM(setsockopt, "zmq_setsockopt") TRIBO_SYM(connect, "zmq_connect")
    TRIBO_SYM(bind, "zmq_bind") TRIBO_SYM(getsockopt, "zmq_getsockopt")
    TRIBO_SYM(send, "zmq_send") TRIBO_SYM(msg_init, "zmq_msg_init")
    TRIBO_SYM(msg_recv, "zmq_msg_recv") TRIBO_SYM(msg_data, "zmq_msg_data")
    TRIBO_SYM(msg_size, "zmq_msg_size") TRIBO_SYM(msg_more, "zmq_msg_more")
    TRIBO_SYM(msg_close, "zmq_msg_close") TRIBO_SYM(poll, "zmq_poll")
    TRIBO_SYM(socket_monitor, "zmq_socket_monitor") TRIBO_SYM(errno_, "zmq_errno")
    TRIBO_SYM(strerror, "zmq_strerror")
#undef TRIBO_SYM
    return true;
  }
};

inline double now_s() {
  timeval tv;
  gettimeofday(&tv, nullptr);
  return tv.tv_sec + 1e-6 * tv.tv_usec;
}

// ---- minimal JSON: the coupler sends flat objects of strings and numbers
inline std::string json_escape(const std::string &s) {
  std::string o;
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    if (static_cast<unsigned char>(c) < 0x20) { o += ' '; continue; }
    o += c;
  }
  return o;
}

inline size_t json_find_value(const std::string &js, const char *key) {
  std::string k = std::string("\"") + key + "\"";
  size_t p = js.find(k);
  if (p == std::string::npos) return p;
  p = js.find(':', p + k.size());
  if (p == std::string::npos) return p;
  ++p;
  while (p < js.size() && (js[p] == ' ' || js[p] == '\t')) ++p;
  return p;
}

inline std::string json_string(const std::string &js, const char *key) {
  size_t p = json_find_value(js, key);
  if (p == std::string::npos || p >= js.size() || js[p] != '"') return "";
  std::string o;
  for (++p; p < js.size() && js[p] != '"'; ++p) {
    if (js[p] == '\\' && p + 1 < js.size()) ++p;
    o += js[p];
  }
  return o;
}

inline bool json_number(const std::string &js, const char *key, double &v) {
  size_t p = json_find_value(js, key);
  if (p == std::string::npos) return false;
  char *end = nullptr;
  v = strtod(js.c_str() + p, &end);
  return end != js.c_str() + p;
}

inline std::string json_num(double v) {
  char b[40];
  snprintf(b, sizeof b, "%.17g", v);
  return b;
}

/* The JSON header frame of a message, written key by key: a flat object of numbers, arrays of
 * numbers and strings (the one place of the format on the C++ side; the keys are
 * tribowire::key, the message types tribowire::msg, both from wire.toml).  Header(t).num(k, v).str() */
class Header {
 public:
  explicit Header(const char *type) : s_("{") { text(tribowire::key::type, type); }
  Header &num(const char *key, double v) {
    put(key) += json_num(v);
    return *this;
  }
  Header &nums(const char *key, const double *v, size_t n) {
    put(key) += '[';
    for (size_t i = 0; i < n; ++i) s_ += (i ? "," : "") + json_num(v[i]);
    s_ += ']';
    return *this;
  }
  Header &text(const char *key, const std::string &v) {
    put(key) += '"' + json_escape(v) + '"';
    return *this;
  }
  Header &json(const char *key, const std::string &v) {   // a value already in JSON
    put(key) += v;
    return *this;
  }
  std::string str() const { return s_ + "}"; }

 private:
  std::string &put(const char *key) {
    if (s_.size() > 1) s_ += ',';
    return (s_ += '"').append(key) += "\":";
  }
  std::string s_;
};

struct Frame {
  const void *data;
  size_t size;
};

class Client {
 public:
  Client() {}
  ~Client() { shutdown(); }

  /* Connects the DEALER socket (and its monitor).  false + err on failure. */
  bool connect(const std::string &endpoint, std::string &err) {
    if (!api_.load(err)) return false;
    endpoint_ = endpoint;
    ctx_ = api_.ctx_new();
    sock_ = api_.socket(ctx_, zabi::DEALER);
    if (!sock_) return zerr("zmq_socket", err);
    int linger = 200;
    api_.setsockopt(sock_, zabi::LINGER, &linger, sizeof linger);
    int64_t maxmsg = int64_t(1) << 31;
    api_.setsockopt(sock_, zabi::MAXMSGSIZE, &maxmsg, sizeof maxmsg);
    char mon[64];
    snprintf(mon, sizeof mon, "inproc://tribo-monitor-%p", static_cast<void *>(this));
    if (api_.socket_monitor(sock_, mon, zabi::EVENT_CONNECTED | zabi::EVENT_DISCONNECTED) != 0)
      return zerr("zmq_socket_monitor", err);
    mon_ = api_.socket(ctx_, zabi::PAIR);
    if (api_.connect(mon_, mon) != 0) return zerr("monitor connect", err);
    if (api_.connect(sock_, endpoint.c_str()) != 0) {
      zerr("zmq_connect", err);
      err = "cannot connect to the coupler at '" + endpoint + "': " + err;
      return false;
    }
    return true;
  }

  bool send(const std::string &header, const std::vector<Frame> &frames, std::string &err) {
    return send_on(sock_, nullptr, header, frames, err);
  }

  /* Receives one multipart message within timeout seconds.  Returns false with
   * err on timeout, on a closed connection, or on an abort/error message of
   * the coupler (then err is the coupler's message). */
  bool recv(std::string &header, std::vector<std::string> &frames, double timeout,
            std::string &err) {
    double deadline = now_s() + timeout;
    while (true) {
      zabi::pollitem_t items[2] = {{sock_, 0, zabi::POLLIN, 0}, {mon_, 0, zabi::POLLIN, 0}};
      double left = deadline - now_s();
      if (left <= 0) {
        err = "no answer from the coupler at '" + endpoint_ + "' for " + json_num(timeout) +
              " s (coupler stalled or died)";
        return false;
      }
      long ms = static_cast<long>(left * 1000) + 1;
      if (ms > 200) ms = 200;
      int rc = api_.poll(items, 2, ms);
      if (rc < 0) return zerr("zmq_poll", err);
      if (items[1].revents & zabi::POLLIN) {
        std::vector<std::string> ev;
        if (!recv_multipart(mon_, ev, err)) return false;
        if (!ev.empty() && ev[0].size() >= 6) {
          uint16_t e;
          memcpy(&e, ev[0].data(), 2);
          if (e == zabi::EVENT_CONNECTED) connected_ = true;
          if (e == zabi::EVENT_DISCONNECTED && connected_) {
            err = "the connection to the coupler at '" + endpoint_ +
                  "' closed (coupler died?)";
            return false;
          }
        }
      }
      if (items[0].revents & zabi::POLLIN) {
        std::vector<std::string> msg;
        if (!recv_multipart(sock_, msg, err)) return false;
        if (msg.empty()) continue;
        header = msg[0];
        frames.assign(msg.begin() + 1, msg.end());
        std::string type = json_string(header, "type");
        if (type == "abort" || type == "error") {
          err = "coupler: " + json_string(header, "message");
          return false;
        }
        return true;
      }
    }
  }

  // ---- the direct data path: point-to-point sockets between DEM and CFD ranks -----
  /* CFD rank: binds a ROUTER at `endpoint` for the DEM ranks that send to it. */
  bool bind_peers(const std::string &endpoint, std::string &err) {
    router_ = api_.socket(ctx_, zabi::ROUTER);
    if (!router_) return zerr("zmq_socket", err);
    int linger = 200;
    api_.setsockopt(router_, zabi::LINGER, &linger, sizeof linger);
    if (api_.bind(router_, endpoint.c_str()) != 0) {
      zerr("zmq_bind", err);
      err = "cannot listen at '" + endpoint + "': " + err;
      return false;
    }
    char buf[512];
    size_t len = sizeof buf;
    if (api_.getsockopt(router_, zabi::LAST_ENDPOINT, buf, &len) != 0) return zerr("zmq_getsockopt", err);
    bound_ = std::string(buf, len > 0 && buf[len - 1] == 0 ? len - 1 : len);
    return true;
  }

  /* The endpoint bind_peers listens at (the real port of tcp://...:*). */
  const std::string &peer_endpoint() const { return bound_; }

  /* Where a CFD rank listens for DEM ranks, beside the coupler's endpoint. */
  static std::string peer_endpoint_for(const std::string &coupler, int rank) {
    if (!coupler.compare(0, 6, "ipc://")) return coupler + ".cfd" + json_num(rank);
    return "tcp://127.0.0.1:*";
  }

  /* DEM rank: the DEALER to peer k (connected on first use to endpoints[k]). */
  void set_peers(const std::vector<std::string> &endpoints) {
    peer_endpoints_ = endpoints;
    dealers_.assign(endpoints.size(), nullptr);
  }

  bool send_peer(int k, const std::string &header, const std::vector<Frame> &frames, std::string &err) {
    if (k < 0 || k >= (int)dealers_.size()) {
      err = "no peer " + json_num(k);
      return false;
    }
    if (!dealers_[k]) {
      void *s = api_.socket(ctx_, zabi::DEALER);
      if (!s) return zerr("zmq_socket", err);
      int linger = 200;
      api_.setsockopt(s, zabi::LINGER, &linger, sizeof linger);
      if (api_.connect(s, peer_endpoints_[k].c_str()) != 0) {
        zerr("zmq_connect", err);
        err = "cannot connect to peer '" + peer_endpoints_[k] + "': " + err;
        api_.close(s);
        return false;
      }
      dealers_[k] = s;
    }
    return send_on(dealers_[k], nullptr, header, frames, err);
  }

  /* CFD rank: answers the DEM rank whose message came with routing id `ident`. */
  bool reply_peer(const std::string &ident, const std::string &header, const std::vector<Frame> &frames,
                  std::string &err) {
    return send_on(router_, &ident, header, frames, err);
  }

  /* One message from a peer within timeout s: `from` is the peer index (DEM side) or the
   * routing id (CFD side).  Watches the coupler's socket too: an abort or error of the
   * coupler, or a closed connection to it, ends the wait with false. */
  bool recv_peer(std::string &from, std::string &header, std::vector<std::string> &frames, double timeout,
                 std::string &err) {
    double deadline = now_s() + timeout;
    std::vector<zabi::pollitem_t> items;
    std::vector<int> which;
    items.push_back({sock_, 0, zabi::POLLIN, 0});
    which.push_back(-2);
    items.push_back({mon_, 0, zabi::POLLIN, 0});
    which.push_back(-3);
    if (router_) {
      items.push_back({router_, 0, zabi::POLLIN, 0});
      which.push_back(-1);
    }
    for (size_t k = 0; k < dealers_.size(); ++k)
      if (dealers_[k]) {
        items.push_back({dealers_[k], 0, zabi::POLLIN, 0});
        which.push_back((int)k);
      }
    // first a look without waiting at the peers' sockets (a message that is there already is
    // taken without a poll, whose system calls cost more than the message), then the poll
    for (bool first = true;; first = false) {
      if (first) {
        for (size_t i = 0; i < items.size(); ++i) items[i].revents = which[i] >= -1 ? zabi::POLLIN : 0;
      } else {
        double left = deadline - now_s();
        if (left <= 0) {
          err = "no message from the other side of the coupling for " + json_num(timeout) +
                " s (a peer stalled or died)";
          return false;
        }
        long ms = static_cast<long>(left * 1000) + 1;
        if (ms > 200) ms = 200;
        if (api_.poll(items.data(), (int)items.size(), ms) < 0) return zerr("zmq_poll", err);
      }
      for (size_t i = 0; i < items.size(); ++i) {
        if (!(items[i].revents & zabi::POLLIN)) continue;
        std::vector<std::string> msg;
        if (which[i] == -3) {
          if (!recv_multipart(mon_, msg, err)) return false;
          if (!msg.empty() && msg[0].size() >= 6) {
            uint16_t e;
            memcpy(&e, msg[0].data(), 2);
            if (e == zabi::EVENT_CONNECTED) connected_ = true;
            if (e == zabi::EVENT_DISCONNECTED && connected_) {
              err = "the connection to the coupler at '" + endpoint_ + "' closed (coupler died?)";
              return false;
            }
          }
          continue;
        }
        void *s = which[i] == -2 ? sock_ : which[i] == -1 ? router_ : dealers_[which[i]];
        bool none = false;
        if (!recv_multipart(s, msg, err, first ? &none : nullptr)) return false;
        if (none) continue;
        if (which[i] == -2) {   // the coupler speaks only to stop the run here
          std::string type = msg.empty() ? "" : json_string(msg[0], "type");
          err = "coupler: " + (type == "abort" || type == "error" ? json_string(msg[0], "message")
                                                                  : "unexpected '" + type + "' message");
          return false;
        }
        size_t h = 0;
        if (which[i] == -1) {
          if (msg.size() < 2) continue;
          from = msg[0];
          h = 1;
        } else {
          if (msg.empty()) continue;
          from = json_num(which[i]);
        }
        header.swap(msg[h]);
        frames.resize(msg.size() - h - 1);
        for (size_t f = 0; f < frames.size(); ++f) frames[f].swap(msg[h + 1 + f]);
        return true;
      }
    }
  }

  void shutdown() {
    if (!api_.h) return;
    for (void *d : dealers_)
      if (d) api_.close(d);
    dealers_.clear();
    if (router_) api_.close(router_);
    router_ = nullptr;
    if (mon_) api_.close(mon_);
    if (sock_) api_.close(sock_);
    if (ctx_) api_.ctx_term(ctx_);
    mon_ = sock_ = ctx_ = nullptr;
  }

 private:
  bool zerr(const char *what, std::string &err) {
    err = std::string(what) + ": " + api_.strerror(api_.errno_());
    return false;
  }
  bool send_on(void *s, const std::string *ident, const std::string &header, const std::vector<Frame> &frames,
               std::string &err) {
    if (ident && api_.send(s, ident->data(), ident->size(), zabi::SNDMORE) < 0) return zerr("send", err);
    int flags = frames.empty() ? 0 : zabi::SNDMORE;
    if (api_.send(s, header.data(), header.size(), flags) < 0) return zerr("send", err);
    for (size_t i = 0; i < frames.size(); ++i) {
      flags = (i + 1 < frames.size()) ? zabi::SNDMORE : 0;
      if (api_.send(s, frames[i].data, frames[i].size, flags) < 0) return zerr("send", err);
    }
    return true;
  }
  /* One multipart message of socket s; none != null: do not wait, *none = true if there is no
   * message (EAGAIN). */
  bool recv_multipart(void *s, std::vector<std::string> &out, std::string &err, bool *none = nullptr) {
    out.clear();
    while (true) {
      zabi::msg_t m;
      api_.msg_init(&m);
      if (api_.msg_recv(&m, s, none && out.empty() ? zabi::DONTWAIT : 0) < 0) {
        api_.msg_close(&m);
        if (none && out.empty() && api_.errno_() == EAGAIN) {
          *none = true;
          return true;
        }
        return zerr("zmq_msg_recv", err);
      }
      out.push_back(std::string(static_cast<const char *>(api_.msg_data(&m)), api_.msg_size(&m)));
      int more = api_.msg_more(&m);
      api_.msg_close(&m);
      if (!more) return true;
    }
  }

  Api api_;
  void *ctx_ = nullptr, *sock_ = nullptr, *mon_ = nullptr, *router_ = nullptr;
  std::vector<void *> dealers_;
  std::vector<std::string> peer_endpoints_;
  std::string bound_;
  bool connected_ = false;
  std::string endpoint_;
};

}  // namespace tribocoupler

#endif
