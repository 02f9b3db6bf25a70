#include "flexarm/io/csv_writer.hpp"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <charconv>
#include <cmath>
#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace flexarm {

// The shortest decimal that reads back as the same double (std::to_chars, C++17): the loader and
// numpy read back every value bit for bit, as with %.17g, at a fraction of printf's cost (printf's
// formatting was a third of a 20-s run of configs/sampled/smooth_1khz.yaml on the exponential plant).
namespace {
std::size_t shortest_number(char* buf, std::size_t size, double v) {
  if (std::isnan(v)) {  // one spelling for every NaN (sign and payload dropped), as %g
    std::memcpy(buf, std::signbit(v) ? "-nan" : "nan", std::signbit(v) ? 4 : 3);
    return std::signbit(v) ? 4 : 3;
  }
  const std::to_chars_result r = std::to_chars(buf, buf + size, v);
  return static_cast<std::size_t>(r.ptr - buf);
}
}  // namespace

std::string csv_number(double v) {
  char buf[40];
  return std::string(buf, shortest_number(buf, sizeof buf, v));
}

namespace {
constexpr int kTempSlots = 1024;
std::atomic<char*> g_temp_files[kTempSlots];

extern "C" void remove_temp_files_and_reraise(int sig) {
  for (auto& slot : g_temp_files) {
    const char* p = slot.load();
    if (p) ::unlink(p);  // async-signal-safe
  }
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}
}  // namespace

TempFileGuard::TempFileGuard(const std::string& temp_path) {
  char* copy = ::strdup(temp_path.c_str());
  if (!copy) return;
  for (int i = 0; i < kTempSlots; ++i) {
    char* expected = nullptr;
    if (g_temp_files[i].compare_exchange_strong(expected, copy)) {
      slot_ = i;
      return;
    }
  }
  std::free(copy);  // table full: not tracked
}

TempFileGuard::~TempFileGuard() {
  if (slot_ >= 0) std::free(g_temp_files[slot_].exchange(nullptr));
}

void install_temp_file_cleanup() {
  struct sigaction sa {};
  sa.sa_handler = remove_temp_files_and_reraise;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND;
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) ::sigaction(sig, &sa, nullptr);
}

CsvWriter::CsvWriter(std::string path, const std::vector<std::string>& header)
    : path_(std::move(path)), guard_(path_ + ".tmp") {
  if (header.empty()) throw std::invalid_argument("CsvWriter: empty header");
  columns_ = header.size();
  const std::string tmp = temp_path();
  file_ = std::fopen(tmp.c_str(), "wb");
  if (!file_) throw std::runtime_error(tmp + ": cannot open for writing (" + std::strerror(errno) + ")");
  std::string h;
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (i) h += ',';
    h += header[i];
  }
  h += '\n';
  if (std::fwrite(h.data(), 1, h.size(), file_) != h.size()) {
    const std::string err = std::strerror(errno);
    discard();
    throw std::runtime_error(tmp + ": write error (" + err + ")");
  }
}

CsvWriter::~CsvWriter() {
  if (!committed_) discard();
}

void CsvWriter::discard() noexcept {
  if (file_) {
    std::fclose(file_);
    file_ = nullptr;
  }
  std::remove(temp_path().c_str());
}

void CsvWriter::row(const double* values, std::size_t count) {
  if (!file_) throw std::logic_error("CsvWriter::row on a closed writer (" + path_ + ")");
  if (count != columns_)
    throw std::invalid_argument("CsvWriter: row with " + std::to_string(count) + " values, header has " +
                                std::to_string(columns_) + " columns (" + path_ + ")");
  line_.clear();
  char buf[40];
  for (std::size_t i = 0; i < count; ++i) {
    if (i) line_ += ',';
    line_.append(buf, shortest_number(buf, sizeof buf, values[i]));
  }
  line_ += '\n';
  if (std::fwrite(line_.data(), 1, line_.size(), file_) != line_.size())
    throw std::runtime_error(temp_path() + ": write error (" + std::strerror(errno) + ")");
  ++rows_;
}

void CsvWriter::commit() {
  if (committed_) return;
  if (!file_) throw std::logic_error("CsvWriter::commit on a closed writer (" + path_ + ")");
  const bool flush_ok = std::fflush(file_) == 0 && !std::ferror(file_);
  const int err_flush = errno;
  const bool close_ok = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!flush_ok || !close_ok) {
    const std::string err = std::strerror(flush_ok ? errno : err_flush);
    discard();
    throw std::runtime_error(temp_path() + ": write error (" + err + ")");
  }
  if (std::rename(temp_path().c_str(), path_.c_str()) != 0) {
    const std::string err = std::strerror(errno);
    discard();
    throw std::runtime_error("cannot rename " + temp_path() + " to " + path_ + " (" + err + ")");
  }
  committed_ = true;
}

void write_text_atomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  const TempFileGuard guard(tmp);  // removed on SIGINT/SIGTERM (install_temp_file_cleanup)
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw std::runtime_error("cannot write '" + tmp + "' (" + std::strerror(errno) + ")");
  const bool written = std::fwrite(text.data(), 1, text.size(), f) == text.size() && std::fflush(f) == 0 && !std::ferror(f);
  const int err = errno;
  const bool closed = std::fclose(f) == 0;
  if (!written || !closed) {
    std::remove(tmp.c_str());
    throw std::runtime_error("I/O error while writing '" + tmp + "' (" + std::strerror(written ? errno : err) + ")");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot rename '" + tmp + "' to '" + path + "': " + why);
  }
}

}  // namespace flexarm
