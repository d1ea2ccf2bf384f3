#include "rrr/view/requests.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <set>

#include "rrr/stage_model.hpp"
#include "rrr/system/experiment.hpp"

namespace rrr::view {
namespace {

// A dotted IPv4 address: four numbers 0-255.
bool is_ipv4(const std::string& a) {
  int parts = 0;
  size_t i = 0;
  while (i <= a.size()) {
    const size_t dot = std::min(a.find('.', i), a.size());
    const std::string p = a.substr(i, dot - i);
    if (p.empty() || p.size() > 3 || !std::all_of(p.begin(), p.end(), ::isdigit) || std::stoi(p) > 255) return false;
    ++parts;
    i = dot + 1;
  }
  return parts == 4;
}

// "HOST:PORT" split at the last colon; port -1 when absent or not a number.
std::pair<std::string, int> split_host_port(const std::string& s) {
  const size_t colon = s.rfind(':');
  if (colon == std::string::npos) return {s, -1};
  const std::string port = s.substr(colon + 1);
  if (port.empty() || port.size() > 5 || !std::all_of(port.begin(), port.end(), ::isdigit)) return {s, -1};
  return {s.substr(0, colon), std::stoi(port)};
}

bool number(const std::string& text, double& v) {
  if (text.empty() || text.size() > 32) return false;
  char* end = nullptr;
  v = std::strtod(text.c_str(), &end);
  return end == text.c_str() + text.size() && std::isfinite(v);
}

std::string bound_text(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

}  // namespace

std::optional<ListenAddress> parse_listen(const std::string& text) {
  const auto [address, port] = split_host_port(text);
  if (port < 0 || port > 65535) return std::nullopt;
  if (address != "localhost" && !is_ipv4(address)) return std::nullopt;
  return ListenAddress{address == "localhost" ? "127.0.0.1" : address, port};
}

bool is_loopback(const std::string& address) { return address.rfind("127.", 0) == 0 || address == "localhost"; }

bool host_allowed(const std::string& host_header, const std::string& listen_address, int port) {
  const auto [host, p] = split_host_port(host_header);
  if (p != port) return false;
  if (host == listen_address) return true;
  if (is_loopback(listen_address)) return host == "localhost" || host == "127.0.0.1";
  return listen_address == "0.0.0.0" && is_ipv4(host);
}

bool origin_allowed(const std::string& origin, const std::string& host_header) {
  return origin.empty() || origin == "http://" + host_header;
}

std::string bearer_token(const std::string& authorization) {
  const std::string scheme = "Bearer ";
  if (authorization.size() <= scheme.size() || authorization.compare(0, scheme.size(), scheme) != 0) return "";
  return authorization.substr(scheme.size());
}

bool token_matches(const std::string& given, const std::string& token) {
  if (given.empty() || token.empty()) return false;
  unsigned diff = given.size() == token.size() ? 0u : 1u;
  for (size_t i = 0; i < token.size(); ++i) {
    diff |= static_cast<unsigned>(static_cast<unsigned char>(token[i]) ^
                                  static_cast<unsigned char>(i < given.size() ? given[i] : 0));
  }
  return diff == 0;
}

std::string new_token() {
  std::random_device rd;  // /dev/urandom on Linux
  std::string t;
  const char* hex = "0123456789abcdef";
  for (int i = 0; i < 16; ++i) {
    const unsigned b = rd() & 0xffu;
    t += hex[b >> 4];
    t += hex[b & 0xfu];
  }
  return t;
}

std::optional<FormError> parse_move_form(const FormFields& fields, MoveForm& out) {
  static const std::set<std::string> known = {"x_mm", "y_mm", "phi_rad", "controller", "model",
                                              "tolerance_um", "tolerance_urad", "max_adjustments", "token"};
  for (const auto& [k, v] : fields) {
    if (known.count(k) == 0) return FormError{"unknown field '" + k.substr(0, 40) + "'"};
    if (fields.count(k) > 1) return FormError{"field '" + k + "' given twice"};
  }
  auto text = [&](const std::string& k, const std::string& dflt) {
    const auto it = fields.find(k);
    return it == fields.end() ? dflt : it->second;
  };
  // A number within [lo, hi] (exclusive of lo when `open_lo`), or the error naming its field.
  auto take = [&](const std::string& k, const std::string& dflt, double lo, double hi, bool open_lo,
                  double& v) -> std::optional<FormError> {
    const std::string t = text(k, dflt);
    if (t.empty() && dflt.empty()) return FormError{"field '" + k + "' is missing"};
    if (!number(t, v)) return FormError{"field '" + k + "': '" + t.substr(0, 32) + "' is not a number"};
    if (v > hi || v < lo || (open_lo && v == lo)) {
      return FormError{"field '" + k + "': " + bound_text(v) + " is outside " + (open_lo ? "(" : "[") +
                       bound_text(lo) + ", " + bound_text(hi) + "]"};
    }
    return std::nullopt;
  };
  double x = 0, y = 0, phi = 0, tol_um = 0, tol_urad = 0, adj = 0;
  for (auto e : {take("x_mm", "", -kMaxTargetMm, kMaxTargetMm, false, x),
                 take("y_mm", "", -kMaxTargetMm, kMaxTargetMm, false, y),
                 take("phi_rad", "0", -kMaxPhiRad, kMaxPhiRad, false, phi),
                 take("tolerance_um", "10", 0, kMaxToleranceUm, true, tol_um),
                 take("tolerance_urad", "0", 0, kMaxToleranceUrad, false, tol_urad),
                 take("max_adjustments", "50", 1, kMaxAdjustments, false, adj)}) {
    if (e) return e;
  }
  if (adj != std::floor(adj)) return FormError{"field 'max_adjustments': a whole number, 1-100"};
  const std::string controller = text("controller", "fuzzy-pi");
  if (controller != "fuzzy-pi" && controller != "pi") {
    return FormError{"field 'controller': '" + controller.substr(0, 32) + "' is neither fuzzy-pi nor pi"};
  }
  const std::string model = text("model", "");
  const auto& names = builtin_model_names();
  if (!model.empty() && model != "controller" && std::find(names.begin(), names.end(), model) == names.end()) {
    return FormError{"field 'model': '" + model.substr(0, 32) + "' is not a built-in model (theoretical, modified-1 ... modified-4, or controller)"};
  }
  out = MoveForm{};
  out.job.target = Pose{x, y, phi};
  out.job.controller = system::controller_code(controller);
  out.job.tolerance_xy_mm = tol_um * 1e-3;
  out.job.tolerance_phi_rad = tol_urad * 1e-6;
  out.job.max_adjustments = static_cast<int16_t>(adj);
  if (!model.empty() && model != "controller") {
    out.job.model = load_model(model);
    out.model_name = model;
  }
  return std::nullopt;
}

}  // namespace rrr::view
