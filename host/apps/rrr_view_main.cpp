// rrr-view: the operator's view. Serves a page that shows the running system live (the camera's
// preview, the stage's target, pose and correction trace, every process's health) and lets a
// person holding the token move and stop the stage. Listens on 127.0.0.1 unless told otherwise.
#include <fstream>
#include <iostream>

#include <CLI/CLI.hpp>

#include "app_common.hpp"
#include "rrr/view/view_node.hpp"

namespace {

// The token from --token-file: its first line, without surrounding blanks; at least 16 characters.
std::string read_token_file(const std::string& path) {
  std::ifstream in(path);
  std::string t;
  if (!in || !std::getline(in, t)) throw std::runtime_error("cannot read the token file " + path);
  const size_t a = t.find_first_not_of(" \t\r"), b = t.find_last_not_of(" \t\r");
  t = a == std::string::npos ? "" : t.substr(a, b - a + 1);
  if (t.size() < 16) throw std::runtime_error("the token in " + path + " is shorter than 16 characters");
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rrr-view: the stage live in a browser (camera, stage, health), and moving it with a token"};
  rrr::apps::CommonOptions common;
  common.period_us = 10000;  // 100 Hz is plenty for a person; the move client needs no more
  rrr::apps::add_common_options(app, common);
  std::string listen = "127.0.0.1:8080", token_file;
  bool read_only = false;
  app.add_option("--listen", listen,
                 "ADDR:PORT to serve on (IPv4 or localhost; port 0: any free one). Anything but 127.0.0.1 "
                 "lets other machines watch: ssh -L is the safer way (docs/operator-view.md)")
      ->capture_default_str();
  app.add_option("--token-file", token_file,
                 "Read the token that moving and stopping need from this file (first line, >= 16 characters); "
                 "default: a new random one, printed on the ready line");
  app.add_flag("--read-only", read_only, "Serve no command at all: watching only");
  rrr::view::ViewShared shared;
  std::unique_ptr<rrr::view::ViewServer> server;  // after `shared`: stopped before it goes
  rrr::apps::ReadyInfo ready;
  return rrr::apps::run_app(app, argc, argv, common, ready, [&](lcm::LCM& lcm) -> std::unique_ptr<rrr::runtime::Node> {
    const auto addr = rrr::view::parse_listen(listen);
    if (!addr) throw std::runtime_error("--listen '" + listen + "' is not ADDR:PORT (e.g. 127.0.0.1:8080)");
    rrr::view::ServerParams sp;
    sp.listen = *addr;
    sp.read_only = read_only;
    if (!read_only) sp.token = token_file.empty() ? rrr::view::new_token() : read_token_file(token_file);
    server = std::make_unique<rrr::view::ViewServer>(sp, shared);
    const std::string where = addr->address + ":" + std::to_string(server->port());
    if (!rrr::view::is_loopback(addr->address)) {
      std::cerr << app.get_name() << ": warning: listening on " << where
                << ": other machines can watch the stage (and move it, with the token)\n";
    }
    rrr::view::ViewParams vp;
    vp.read_only = read_only;
    vp.listen = where;
    ready.in = {rrr::channels::kVisionPreview, rrr::channels::kPose, rrr::channels::kStatus, rrr::channels::kMove,
                rrr::channels::kVisionStatus, "RRR_BRIDGE_STATUS", rrr::channels::kProcess, rrr::channels::kEncoder};
    if (!read_only) ready.out = {rrr::channels::kModel, rrr::channels::kMove};
    // The token rides in the address's fragment, which the browser never sends: the page reads it.
    ready.what = "page http://" + where + "/" + (read_only ? ", read-only" : "#token=" + sp.token + ", token " + sp.token);
    return std::make_unique<rrr::view::ViewNode>(lcm, vp, shared);
  });
}
