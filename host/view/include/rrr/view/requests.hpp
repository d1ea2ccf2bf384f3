// The operator's view's rules for who may do what, as pure functions of a request's parts: the
// Host and Origin a browser sends (against DNS rebinding and cross-site requests), the token that
// moving and stopping need, and the move form read into a move job with every field's range
// checked. The server applies them before anything can reach the bus; nothing here does I/O.
#pragma once

#include <map>
#include <optional>
#include <string>

#include "rrr/system/move_client.hpp"

namespace rrr::view {

// --listen ADDR:PORT: an IPv4 address (or "localhost") and a port (0: any free one).
struct ListenAddress {
  std::string address;  // "127.0.0.1", "0.0.0.0", "192.168.1.20"
  int port = 0;
};
// nullopt when the text is not ADDR:PORT with a dotted IPv4 address or localhost and a port 0-65535.
std::optional<ListenAddress> parse_listen(const std::string& text);
bool is_loopback(const std::string& address);

// The Host header names this server: the address it listens on with the port bound, or, on
// loopback, localhost / 127.0.0.1; on 0.0.0.0 any IPv4 address (a literal cannot be rebound). A
// name that only DNS gives (evil.example resolving to 127.0.0.1) is refused.
bool host_allowed(const std::string& host_header, const std::string& listen_address, int port);
// No Origin (a command-line client), or exactly this server's own origin http://<Host>.
bool origin_allowed(const std::string& origin, const std::string& host_header);

// The token of "Authorization: Bearer T" ("" when the header is absent or of another scheme).
std::string bearer_token(const std::string& authorization);
// Compares in time independent of where they differ; an empty `given` never matches.
bool token_matches(const std::string& given, const std::string& token);
// 32 hex digits from the system's random source.
std::string new_token();

// What the view does when told that the form fields are bad: the reason, for a 400.
struct FormError {
  std::string what;
};

// A move form: x_mm, y_mm, phi_rad (target), controller (fuzzy-pi | pi), model (a built-in
// model's name, or "" / "controller": the one the controller has), tolerance_um (0, 1000],
// tolerance_urad [0, 10000] (0: the controller's rule), max_adjustments 1-100, and the token
// field (ignored here). Any other field, a field twice, a value that is not a finite number in
// its range: a FormError. The job's request_id and start are the caller's to set.
using FormFields = std::multimap<std::string, std::string>;
struct MoveForm {
  system::MoveJob job;
  std::string model_name;  // "" : the controller's own
};
std::optional<FormError> parse_move_form(const FormFields& fields, MoveForm& out);

// The form fields and their bounds, as the page and the error messages state them.
inline constexpr double kMaxTargetMm = 500;      // |x|, |y|: far beyond any stage, inside the wire's nm
inline constexpr double kMaxPhiRad = 3.14159;    // |phi|
inline constexpr double kMaxToleranceUm = 1000;  // the controller's bound: (0, 1 mm]
inline constexpr double kMaxToleranceUrad = 10000;
inline constexpr int kMaxAdjustments = 100;
inline constexpr size_t kMaxBodyBytes = 4096;    // a move form is ~200 bytes

}  // namespace rrr::view
