#include "args.h"

#include "commands.h"

#include <charconv>
#include <cstdio>
#include <cmath>
#include <sstream>

namespace hoidini::cli {

namespace {

template <class T>
bool parse_number(const std::string& v, T& out) {
  T x{};
  const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
  if (v.empty() || ec != std::errc() || end != v.data() + v.size()) return false;
  if constexpr (std::is_floating_point_v<T>)
    if (!std::isfinite(x)) return false;
  out = x;
  return true;
}

}  // namespace

bool parse_value(const std::string& text, std::string& out) {
  out = text;
  return true;
}
bool parse_value(const std::string& text, int& out) { return parse_number(text, out); }
bool parse_value(const std::string& text, int64_t& out) { return parse_number(text, out); }
bool parse_value(const std::string& text, uint64_t& out) { return parse_number(text, out); }
bool parse_value(const std::string& text, double& out) { return parse_number(text, out); }
bool parse_value(const std::string& text, std::vector<std::string>& out) {
  out = split_list(text);
  return true;
}

template <class T>
bool parse_value(const std::string& text, std::array<T, 2>& out) {
  const std::vector<std::string> parts = split_list(text);
  std::array<T, 2> p{};
  if (parts.size() != 2 || text.find(",,") != std::string::npos) return false;
  for (size_t i = 0; i < 2; ++i)
    if (!parse_number(parts[i], p[i])) return false;
  out = p;
  return true;
}
template bool parse_value(const std::string&, std::array<int64_t, 2>&);
template bool parse_value(const std::string&, std::array<double, 2>&);

std::string expected(const std::string&) { return "must be text"; }
std::string expected(const int&) { return "must be an integer"; }
std::string expected(const int64_t&) { return "must be an integer"; }
std::string expected(const uint64_t&) { return "must be a non-negative integer"; }
std::string expected(const double&) { return "must be a number"; }
std::string expected(const std::vector<std::string>&) { return "must be a comma-separated list"; }
std::string expected(const std::array<int64_t, 2>&) { return "must be two integers"; }
std::string expected(const std::array<double, 2>&) { return "must be two numbers"; }

std::optional<int> parse_command(Args& args, const std::vector<std::string>& words, const std::string& command,
                                 const std::function<void()>& check, const std::string& epilogue) {
  try {
    if (!args.parse(words)) {
      std::printf("%s%s", args.usage().c_str(), epilogue.c_str());
      return 0;
    }
    if (check) check();
  } catch (const UsageError& e) {
    return failure(command, e.what(), 2);
  }
  return std::nullopt;
}

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

Args& Args::flag(const std::string& name, bool& target, const std::string& help) {
  options_.push_back({name, "", help, nullptr, &target});
  return *this;
}

Args& Args::custom(const std::string& name, std::function<std::string(const std::string&)> parse,
                   const std::string& metavar, const std::string& help) {
  options_.push_back({name, metavar, help, std::move(parse), nullptr});
  return *this;
}

Args::Option* Args::find(const std::string& name) {
  for (Option& o : options_)
    if (o.name == name) return &o;
  return nullptr;
}

bool Args::parse(const std::vector<std::string>& args) {
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") return false;
    Option* o = find(a);
    if (!o) throw UsageError("unknown option '" + a + "' (see --help)");
    if (o->flag) {
      *o->flag = true;
      continue;
    }
    if (i + 1 >= args.size()) throw UsageError(a + " needs a value");
    if (const std::string why = o->parse(args[++i]); !why.empty()) throw UsageError(a + " " + why);
  }
  return true;
}

std::string Args::usage() const {
  std::string out = synopsis_ + "\n";
  constexpr size_t kColumn = 25;
  for (const Option& o : options_) {
    std::string head = "  " + o.name + (o.metavar.empty() ? "" : " " + o.metavar);
    head += head.size() + 1 < kColumn ? std::string(kColumn - head.size(), ' ') : "\n" + std::string(kColumn, ' ');
    std::string help = o.help;
    for (size_t p = 0; (p = help.find('\n', p)) != std::string::npos; p += kColumn + 1)
      help.insert(p + 1, std::string(kColumn, ' '));
    out += head + help + "\n";
  }
  return out;
}

}  // namespace hoidini::cli
