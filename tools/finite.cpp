#include "tools/finite.hpp"

#include <yaml-cpp/yaml.h>

#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>

namespace rins::tools {
namespace {

bool is_alpha(char c) { return std::isalpha(static_cast<unsigned char>(c)) != 0; }
bool is_word(char c) { return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_'; }

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(a[i])) != b[i]) return false;
  return true;
}

/// The line of `text` around `offset` and its number (1-based).
std::pair<std::string_view, std::size_t> line_at(std::string_view text, std::size_t offset) {
  const std::size_t newline = offset == 0 ? std::string_view::npos : text.rfind('\n', offset - 1);
  const std::size_t b = newline == std::string_view::npos ? 0 : newline + 1;
  const std::size_t e = std::min(text.find('\n', offset), text.size());
  std::size_t number = 1;
  for (std::size_t i = 0; i < b; ++i) number += text[i] == '\n';
  return {text.substr(b, e - b), number};
}

std::string number_text(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return format_double(v);
}

void walk_yaml(const YAML::Node& node, const std::string& path, const std::string& what) {
  if (node.IsMap()) {
    for (auto it = node.begin(); it != node.end(); ++it) {
      const std::string key = it->first.IsScalar() ? it->first.Scalar() : "?";
      if (key == "name" || key == "description") continue;  // free text
      walk_yaml(it->second, path.empty() ? key : path + "." + key, what);
    }
  } else if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) walk_yaml(node[i], path + "[" + std::to_string(i) + "]", what);
  } else if (node.IsScalar() && node.Tag() != "!") {  // a plain (unquoted) scalar
    const std::string& s = node.Scalar();
    const NonFiniteToken t = find_non_finite(s);
    if (t && t.offset == 0 && t.length == s.size())
      throw NumericalError(what + ":" + std::to_string(node.Mark().line + 1) + ": " + path +
                           ": non-finite number '" + s + "' (a non-finite number is never written)");
  }
}

}  // namespace

NonFiniteToken find_non_finite(std::string_view text) {
  const auto boundary = [](char c) { return !(is_word(c) || c == '.' || c == '/' || c == '\\'); };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c != 'n' && c != 'N' && c != 'i' && c != 'I') continue;
    if (i > 0 && is_word(text[i - 1])) continue;  // inside a word or a number
    std::size_t j = i;
    while (j < text.size() && is_alpha(text[j])) ++j;
    const std::string_view word = text.substr(i, j - i);
    if (!iequals(word, "nan") && !iequals(word, "inf") && !iequals(word, "infinity")) {
      i = j;
      continue;
    }
    std::size_t begin = i;
    if (begin > 0 && text[begin - 1] == '.') --begin;
    if (begin > 0 && (text[begin - 1] == '-' || text[begin - 1] == '+')) --begin;
    if (begin > 0 && !boundary(text[begin - 1])) continue;
    std::size_t end = j;
    if (end < text.size() && text[end] == '(') {  // glibc: nan(0x8000000000000)
      std::size_t k = end + 1;
      while (k < text.size() && k < end + 40 && is_word(text[k])) ++k;
      if (k < text.size() && text[k] == ')') end = k + 1;
    }
    if (end < text.size()) {
      const char r = text[end];
      const bool dot_then_word = r == '.' && end + 1 < text.size() && is_word(text[end + 1]);
      if (is_word(r) || r == '/' || r == '\\' || dot_then_word) continue;
    }
    return {begin, end - begin};
  }
  return {};
}

void check_printed_text(std::string_view text, const std::string& what, std::span<const std::string> verbatim) {
  std::string masked(text);
  for (const std::string& v : verbatim) {
    if (v.empty()) continue;
    for (std::size_t at = masked.find(v); at != std::string::npos; at = masked.find(v, at + v.size()))
      masked.replace(at, v.size(), std::string(v.size(), ' '));
  }
  const NonFiniteToken t = find_non_finite(masked);
  if (!t) return;
  const auto [line, number] = line_at(text, t.offset);
  throw NumericalError(what + ", line " + std::to_string(number) + ": non-finite number '" +
                       std::string(text.substr(t.offset, t.length)) + "' in: " + std::string(line) +
                       " (a non-finite number is never printed)");
}

void check_yaml_text(std::string_view text, const std::string& what) {
  walk_yaml(YAML::Load(std::string(text)), "", what);
}

void write_yaml_file(const std::string& path, const std::string& text, const std::string& shown) {
  check_yaml_text(text, shown);
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  file << text;
  file.close();
  if (!file) throw std::runtime_error("cannot write " + shown);
}

void check_finite(const models::ImuParameters& p, const std::string& what) {
  const auto vec = [&](const char* name, const Eigen::Vector3d& v) {
    for (int i = 0; i < 3; ++i)
      if (!std::isfinite(v[i]))
        throw NumericalError(what + ": " + name + "[" + std::to_string(i) + "] is " + number_text(v[i]));
  };
  vec("gyro bias", p.gyro_bias);
  for (int r = 0; r < 3; ++r) vec("gyro scale/misalignment row", p.gyro_scale_misalignment.row(r).transpose());
  vec("accelerometer bias", p.accel_bias);
  vec("accelerometer scale factor", p.accel_scale);
  const std::pair<const char*, double> angles[] = {
      {"beta_ax", p.install.beta_ax},     {"beta_ay", p.install.beta_ay},     {"alpha_ax", p.install.alpha_ax},
      {"alpha_ay", p.install.alpha_ay},   {"delta_azx", p.install.delta_azx}, {"delta_azy", p.install.delta_azy}};
  for (const auto& [name, v] : angles)
    if (!std::isfinite(v)) throw NumericalError(what + ": installation angle " + name + " is " + number_text(v));
  const char* arms[] = {"lever arm of the x accelerometer", "lever arm of the y accelerometer",
                        "lever arm of the z accelerometer"};
  for (int k = 0; k < 3; ++k) vec(arms[k], p.lever_arm[static_cast<std::size_t>(k)]);
}

std::string nav_state_problem(const nav::NavState& x) {
  const Eigen::Vector4d q = x.q_s_n.coeffs();
  if (!q.allFinite()) return "the attitude quaternion is not finite";
  if (!x.v_n.allFinite())
    return "the velocity is not finite (" + number_text(x.v_n.x()) + ", " + number_text(x.v_n.y()) + ", " +
           number_text(x.v_n.z()) + " m/s ENU)";
  if (!std::isfinite(x.position.lat_rad) || !std::isfinite(x.position.lon_rad) || !std::isfinite(x.position.height_m))
    return "the position is not finite";
  if (const double speed = x.v_n.norm(); speed > kMaxSpeedAtRestMs)
    return "the speed " + format_double(std::round(speed * 10.0) / 10.0) + " m/s is beyond the " +
           format_double(kMaxSpeedAtRestMs) + " m/s a base at rest can reach: the solution has diverged";
  return {};
}

std::string shown_path(const std::string& path) {
  const std::filesystem::path p(path);
  const std::string file = p.filename().string();
  const std::size_t at = file.rfind(".tmp.");
  if (file.size() < 2 || file[0] != '.' || at == std::string::npos || at < 2 || at + 5 >= file.size()) return path;
  for (std::size_t i = at + 5; i < file.size(); ++i)
    if (!std::isdigit(static_cast<unsigned char>(file[i]))) return path;
  return (p.parent_path() / file.substr(1, at - 1)).string();
}

}  // namespace rins::tools
