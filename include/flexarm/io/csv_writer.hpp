#pragma once
/// @file csv_writer.hpp
/// CSV output that appears only when complete: rows go to `<path>.tmp`, commit() renames it to
/// `<path>`; destroying the writer without commit() removes the temporary file, so a failed run
/// leaves no (partial) output file behind. Numbers are printed with 17 significant digits
/// (they read back bit-identically).
#include <cstdio>
#include <initializer_list>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace flexarm {

/// Registers a temporary output file (CsvWriter's <path>.tmp, write_text_atomically's) for the
/// interrupt cleanup below while it is alive. Not RT (allocates a copy of the path).
class TempFileGuard {
 public:
  explicit TempFileGuard(const std::string& temp_path);
  ~TempFileGuard();
  TempFileGuard(const TempFileGuard&) = delete;
  TempFileGuard& operator=(const TempFileGuard&) = delete;

 private:
  int slot_ = -1;
};

/// Installs SIGINT, SIGTERM and SIGHUP handlers that remove every registered temporary file and
/// then terminate the process with the signal's default action (so an interrupted run leaves
/// neither the output nor a .tmp file). A SIGKILL cannot be handled: it leaves the .tmp file
/// (never the final name). For programs (flexarm-sim), not for library users who own their
/// signal handling. At most 1024 files are tracked at once (more are still written, untracked).
void install_temp_file_cleanup();

/// Writes `text` to `<path>.tmp` and renames it to `path` (the one atomic-write helper; CsvWriter
/// below is its streaming form): the file appears complete or not at all. Throws
/// std::runtime_error naming the file; the temporary file is removed on failure and, while it
/// exists, registered for the interrupt cleanup. Not RT.
void write_text_atomically(const std::string& path, const std::string& text);

class CsvWriter {
 public:
  /// Opens `<path>.tmp` and writes the header line. Throws std::runtime_error naming the file.
  CsvWriter(std::string path, const std::vector<std::string>& header);
  ~CsvWriter();
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;

  /// One row; must have as many values as the header has columns (std::invalid_argument).
  void row(const double* values, std::size_t count);
  void row(std::initializer_list<double> values) { row(values.begin(), values.size()); }
  void row(const std::vector<double>& values) { row(values.data(), values.size()); }

  /// Flush, close and rename the temporary file to path(). Throws std::runtime_error on an I/O
  /// error (the temporary file is then removed). Rows cannot be added afterwards.
  void commit();

  const std::string& path() const noexcept { return path_; }
  std::string temp_path() const { return path_ + ".tmp"; }
  std::size_t rows() const noexcept { return rows_; }
  std::size_t columns() const noexcept { return columns_; }
  bool committed() const noexcept { return committed_; }

 private:
  void discard() noexcept;
  std::string path_;
  TempFileGuard guard_;
  std::FILE* file_ = nullptr;
  std::size_t columns_ = 0, rows_ = 0;
  bool committed_ = false;
  std::string line_;
};

/// The shortest decimal that reads back as the same double (std::to_chars; NaN as nan / -nan):
/// what CsvWriter writes.
std::string csv_number(double v);


}  // namespace flexarm
