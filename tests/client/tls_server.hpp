#pragma once
// A raw https server for client tests: a self-signed certificate made in memory (for 127.0.0.1),
// and a thread that accepts one connection on an ephemeral port of 127.0.0.1, reads a request head,
// writes `head` and then `flood` again and again (if not empty) until the client goes, 30 s pass
// or the server is destroyed. OpenSSL 3 (Debian's libssl-dev, which cpp-httplib's client links).

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/ssl.h>
#include <openssl/x509v3.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <stdexcept>
#include <string>
#include <thread>

#include "client/scripted_server.hpp"

namespace armplan::testing {

struct SelfSigned {
  std::string certificate_pem;
  std::string key_pem;
};

// A P-256 key and a certificate for IP 127.0.0.1 valid for an hour, its own CA.
inline SelfSigned make_self_signed() {
  EVP_PKEY* key = EVP_EC_gen("P-256");
  X509* x = X509_new();
  if (key == nullptr || x == nullptr) throw std::runtime_error("openssl: no key or certificate");
  X509_set_version(x, 2);
  ASN1_INTEGER_set(X509_get_serialNumber(x), 1);
  X509_gmtime_adj(X509_getm_notBefore(x), -60);
  X509_gmtime_adj(X509_getm_notAfter(x), 3600);
  X509_set_pubkey(x, key);
  X509_NAME* name = X509_get_subject_name(x);
  X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_ASC, reinterpret_cast<const unsigned char*>("127.0.0.1"),
                             -1, -1, 0);
  X509_set_issuer_name(x, name);
  X509V3_CTX ctx;
  X509V3_set_ctx_nodb(&ctx);
  X509V3_set_ctx(&ctx, x, x, nullptr, nullptr, 0);
  for (const auto& [nid, value] : {std::pair{NID_subject_alt_name, "IP:127.0.0.1"},
                                   std::pair{NID_basic_constraints, "critical,CA:TRUE"}}) {
    X509_EXTENSION* ext = X509V3_EXT_conf_nid(nullptr, &ctx, nid, value);
    X509_add_ext(x, ext, -1);
    X509_EXTENSION_free(ext);
  }
  X509_sign(x, key, EVP_sha256());
  auto pem = [](auto write) {
    BIO* bio = BIO_new(BIO_s_mem());
    write(bio);
    char* data = nullptr;
    const long size = BIO_get_mem_data(bio, &data);
    std::string out(data, static_cast<size_t>(size));
    BIO_free(bio);
    return out;
  };
  SelfSigned out;
  out.certificate_pem = pem([&](BIO* b) { PEM_write_bio_X509(b, x); });
  out.key_pem = pem([&](BIO* b) { PEM_write_bio_PrivateKey(b, key, nullptr, nullptr, 0, nullptr, nullptr); });
  X509_free(x);
  EVP_PKEY_free(key);
  return out;
}

class TlsRawServer {
 public:
  TlsRawServer(const SelfSigned& identity, std::string head, std::string flood)
      : head_(std::move(head)), flood_(std::move(flood)) {
    ctx_ = SSL_CTX_new(TLS_server_method());
    BIO* cert =
        BIO_new_mem_buf(identity.certificate_pem.data(), static_cast<int>(identity.certificate_pem.size()));
    BIO* key = BIO_new_mem_buf(identity.key_pem.data(), static_cast<int>(identity.key_pem.size()));
    X509* x = PEM_read_bio_X509(cert, nullptr, nullptr, nullptr);
    EVP_PKEY* k = PEM_read_bio_PrivateKey(key, nullptr, nullptr, nullptr);
    const bool ok = ctx_ != nullptr && x != nullptr && k != nullptr &&
                    SSL_CTX_use_certificate(ctx_, x) == 1 && SSL_CTX_use_PrivateKey(ctx_, k) == 1;
    X509_free(x);
    EVP_PKEY_free(k);
    BIO_free(cert);
    BIO_free(key);
    if (!ok) throw std::runtime_error("openssl: cannot load the test identity");
    listen_fd_ = listen_on_loopback(port_);
    thread_ = std::thread([this] { serve(); });
  }
  ~TlsRawServer() {
    stop_ = true;
    ::shutdown(listen_fd_, SHUT_RDWR);
    thread_.join();
    ::close(listen_fd_);
    SSL_CTX_free(ctx_);
  }
  TlsRawServer(const TlsRawServer&) = delete;
  TlsRawServer& operator=(const TlsRawServer&) = delete;
  std::string url() const { return "https://127.0.0.1:" + std::to_string(port_); }

 private:
  void serve() {
    // A write to a client that has gone must fail here, not raise SIGPIPE in the test process.
    sigset_t pipe;
    sigemptyset(&pipe);
    sigaddset(&pipe, SIGPIPE);
    pthread_sigmask(SIG_BLOCK, &pipe, nullptr);
    const int fd = ::accept(listen_fd_, nullptr, nullptr);
    if (fd < 0) return;
    SSL* ssl = SSL_new(ctx_);
    SSL_set_fd(ssl, fd);
    if (SSL_accept(ssl) == 1) {
      char buffer[16384];
      std::string request;
      // The whole request, its body too: closing with bytes unread would reset the connection
      // before the client has read the answer.
      auto whole = [&] {
        const size_t head_end = request.find("\r\n\r\n");
        if (head_end == std::string::npos) return false;
        const size_t at = request.find("Content-Length: ");
        const size_t length =
            at == std::string::npos || at > head_end ? 0 : std::stoul(request.substr(at + 16));
        return request.size() >= head_end + 4 + length;
      };
      while (!whole()) {
        const int n = SSL_read(ssl, buffer, sizeof buffer);
        if (n <= 0) break;
        request.append(buffer, static_cast<size_t>(n));
      }
      bool open = SSL_write(ssl, head_.data(), static_cast<int>(head_.size())) > 0;
      // Non-blocking from here: a client that stops reading must not hold the server past its end.
      ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
      const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(30);
      while (open && !flood_.empty() && !stop_ && std::chrono::steady_clock::now() < end) {
        const int sent = SSL_write(ssl, flood_.data(), static_cast<int>(flood_.size()));
        if (sent > 0) continue;
        const int why = SSL_get_error(ssl, sent);
        if (why != SSL_ERROR_WANT_WRITE && why != SSL_ERROR_WANT_READ) {
          open = false;
          break;
        }
        pollfd p{fd, static_cast<short>(why == SSL_ERROR_WANT_WRITE ? POLLOUT : POLLIN), 0};
        ::poll(&p, 1, 100);
      }
      if (open && flood_.empty()) {
        // Wait for the client to close (it has what it needs), at most a few seconds.
        pollfd p{fd, POLLIN, 0};
        ::poll(&p, 1, 5000);
      }
      SSL_shutdown(ssl);
    }
    SSL_free(ssl);
    ::close(fd);
  }

  std::string head_, flood_;
  SSL_CTX* ctx_ = nullptr;
  int listen_fd_ = -1, port_ = 0;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace armplan::testing
