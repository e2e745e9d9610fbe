// The command line's options: each subcommand declares its options once (name, target, metavar,
// help) and parses its arguments in one loop. A problem (an unknown option, a missing or malformed
// value) is a UsageError whose one-line message names the option; the help text is generated from
// the declarations.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace hoidini::cli {

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Args {
 public:
  // `synopsis` is the usage line ("usage: hoidini generate --prompt TEXT ... [options]").
  explicit Args(std::string synopsis) : synopsis_(std::move(synopsis)) {}

  // A value option; the value is parsed into the target's type: std::string, int64_t, uint64_t,
  // double, their std::optional, std::vector<std::string> (a comma-separated list) or
  // std::optional<std::array<int64_t|double, 2>> ("A,B"); int too. `help` may hold '\n' for more lines.
  template <class T>
  Args& option(const std::string& name, T& target, const std::string& metavar, const std::string& help);
  // An option without a value.
  Args& flag(const std::string& name, bool& target, const std::string& help);
  // A value option with its own parser, which returns "" or why the value is bad (it reads after
  // the option's name: "must be ..."); it may be given more than once.
  Args& custom(const std::string& name, std::function<std::string(const std::string&)> parse,
               const std::string& metavar, const std::string& help);

  // Parses args (the words after the subcommand). Returns false when --help or -h was given (the
  // caller prints usage()). Throws UsageError.
  bool parse(const std::vector<std::string>& args);
  // The synopsis and one line (or more) per option, aligned.
  std::string usage() const;

 private:
  struct Option {
    std::string name, metavar, help;
    std::function<std::string(const std::string&)> parse;  // null for a flag
    bool* flag = nullptr;
  };
  Option* find(const std::string& name);
  std::string synopsis_;
  std::vector<Option> options_;
};

// The value parsers behind option(): false unless the whole text is one value of the type.
bool parse_value(const std::string& text, std::string& out);
bool parse_value(const std::string& text, int& out);
bool parse_value(const std::string& text, int64_t& out);
bool parse_value(const std::string& text, uint64_t& out);
bool parse_value(const std::string& text, double& out);
bool parse_value(const std::string& text, std::vector<std::string>& out);
template <class T>
bool parse_value(const std::string& text, std::array<T, 2>& out);
template <class T>
bool parse_value(const std::string& text, std::optional<T>& out) {
  T v{};
  if (!parse_value(text, v)) return false;
  out = std::move(v);
  return true;
}

// What a malformed value should have been, for the message ("must be an integer").
std::string expected(const std::string&);
std::string expected(const int&);
std::string expected(const int64_t&);
std::string expected(const uint64_t&);
std::string expected(const double&);
std::string expected(const std::vector<std::string>&);
std::string expected(const std::array<int64_t, 2>&);
std::string expected(const std::array<double, 2>&);
template <class T>
std::string expected(const std::optional<T>&) {
  return expected(T{});
}

// Whether a target holds a pair ("A,B"), whose message names the metavar ("two integers P1,P2").
template <class T>
struct is_pair : std::false_type {};
template <class T>
struct is_pair<std::array<T, 2>> : std::true_type {};
template <class T>
struct is_pair<std::optional<T>> : is_pair<T> {};

template <class T>
Args& Args::option(const std::string& name, T& target, const std::string& metavar, const std::string& help) {
  return custom(
      name,
      [&target, metavar](const std::string& v) -> std::string {
        if (parse_value(v, target)) return "";
        return expected(target) + (is_pair<T>::value ? " " + metavar : "") + ", got '" + v + "'";
      },
      metavar, help);
}

// A subcommand's prologue: parses `words` and runs `check` (which throws UsageError for combinations
// that make no sense). Returns nullopt to go on, else the exit status: 0 after --help printed the
// usage (and `epilogue`), 2 after "hoidini <command>: <why>" went to stderr.
std::optional<int> parse_command(Args& args, const std::vector<std::string>& words, const std::string& command,
                                 const std::function<void()>& check = {}, const std::string& epilogue = "");

// Splits "a,b,c" at commas, dropping empty items.
std::vector<std::string> split_list(const std::string& text);

}  // namespace hoidini::cli
