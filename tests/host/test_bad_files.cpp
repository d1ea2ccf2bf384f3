// The real processes refuse bad model and calibration files at start-up: rrr-controller --model,
// rrr-vision --camera / --stage, and the `rrr` commands that read these files exit non-zero and
// print one error naming the file and the field. The same processes given the good files start
// (so a refusal is the file's doing). LCM is memq:// throughout: nothing touches the network.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

extern char** environ;

namespace {

struct ProcessResult {
  int status = -1;  // exit code; -1 killed by a signal, -2 killed after the deadline
  std::string out, err;
};

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Runs `bin args...` with stdin from /dev/null; kills it after `deadline_s` (a hang is a failure,
// not a stuck test).
ProcessResult run(const std::string& bin, const std::vector<std::string>& args, const std::string& dir,
        double deadline_s = 30) {
  const std::string out = dir + "/stdout", err = dir + "/stderr";
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<std::string> argv_s = {bin};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& s : argv_s) argv.push_back(s.data());
  argv.push_back(nullptr);
  ProcessResult r;
  pid_t pid = 0;
  if (posix_spawn(&pid, bin.c_str(), &fa, nullptr, argv.data(), environ) == 0) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(deadline_s);
    int st = 0;
    for (;;) {
      const pid_t w = waitpid(pid, &st, WNOHANG);
      if (w == pid) {
        r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
        break;
      }
      if (std::chrono::steady_clock::now() > end) {
        kill(pid, SIGKILL);
        waitpid(pid, &st, 0);
        r.status = -2;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  posix_spawn_file_actions_destroy(&fa);
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

const std::string kModel = R"(name: test
chains:
  - {a_mm: 245.0, b_mm: 242.0, h_mm: 112.0, d_mm: 400.0, alpha_deg: 210.0, beta_deg: 210.0, zero_offset_deg: 0.0, elbow: 1}
  - {a_mm: 245.0, b_mm: 242.0, h_mm: 112.0, d_mm: 400.0, alpha_deg: 330.0, beta_deg: 330.0, zero_offset_deg: 0.0, elbow: 1}
  - {a_mm: 245.0, b_mm: 242.0, h_mm: 112.0, d_mm: 400.0, alpha_deg: 90.0, beta_deg: 90.0, zero_offset_deg: 0.0, elbow: 1}
)";

const std::string kCamera = R"(%YAML:1.0
---
image_width: 2048
image_height: 2048
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 2909.1, 0., 1023.5, 0., 2909.1, 1023.5, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -0.05, 0.01, 0., 0., 0. ]
avg_reprojection_error: 0.
)";

const std::string kStage = R"(%YAML:1.0
---
pixel_to_stage: !!opencv-matrix
   rows: 2
   cols: 3
   dt: d
   data: [ 0.1, 0., -102.35, 0., -0.1, 102.35 ]
marker_layout: !!opencv-matrix
   rows: 3
   cols: 2
   dt: d
   data: [ -9.5, -7., -9.5, 14., 19., -7. ]
)";

std::string with(std::string s, const std::string& from, const std::string& to) {
  const auto p = s.find(from);
  if (p == std::string::npos) {
    ADD_FAILURE() << "pattern not found: " << from;
    return s;
  }
  return s.replace(p, from.size(), to);
}

class BadFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/rrr_bad_files_XXXXXX";
    dir_ = mkdtemp(tmpl);
    good_model_ = write("good_model.yaml", kModel);
    good_camera_ = write("good_camera.yaml", kCamera);
    good_stage_ = write("good_stage.yaml", kStage);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) {
    const std::string p = dir_ + "/" + name;
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
  // Runs and expects a non-zero exit with an error naming `file` and holding every needle.
  void expect_refused(const std::string& bin, const std::vector<std::string>& args, const std::string& file,
                      std::initializer_list<std::string> needles) {
    const ProcessResult r = run(bin, args, dir_);
    std::string cmd = bin;
    for (const auto& a : args) cmd += " " + a;
    SCOPED_TRACE(cmd);
    EXPECT_GT(r.status, 0) << "exit " << r.status << "\nstderr: " << r.err;
    EXPECT_NE(r.err.find(file), std::string::npos) << "stderr does not name " << file << ": " << r.err;
    for (const auto& n : needles) EXPECT_NE(r.err.find(n), std::string::npos) << "stderr lacks '" << n << "': " << r.err;
  }

  std::string dir_, good_model_, good_camera_, good_stage_;
};

TEST_F(BadFiles, TheGoodFilesStartEveryProcess) {
  const ProcessResult c = run(RRR_CONTROLLER_BIN, {"--lcm-url", "memq://", "--model", good_model_, "--duration", "0.2"}, dir_);
  EXPECT_EQ(c.status, 0) << c.err;
  const ProcessResult v = run(RRR_VISION_BIN, {"--lcm-url", "memq://", "--camera", good_camera_, "--stage", good_stage_,
                                     "--duration", "0.2"}, dir_);
  EXPECT_EQ(v.status, 0) << v.err;
  const ProcessResult k = run(RRR_BIN, {"ik", "--model", good_model_, "--in", write("in.csv", "0,0,0\n")}, dir_);
  EXPECT_EQ(k.status, 0) << k.err;
}

TEST_F(BadFiles, ControllerRefusesABadModel) {
  const std::string neg = write("neg.yaml", with(kModel, "a_mm: 245.0", "a_mm: -245.0"));
  expect_refused(RRR_CONTROLLER_BIN, {"--lcm-url", "memq://", "--model", neg}, neg,
                 {"rrr-controller: error", "chains[1].a_mm", "negative"});
  const std::string nan = write("nan.yaml", with(kModel, "beta_deg: 330.0", "beta_deg: .nan"));
  expect_refused(RRR_CONTROLLER_BIN, {"--lcm-url", "memq://", "--model", nan}, nan, {"chains[2].beta_deg", "NaN"});
  const std::string missing = write("missing.yaml", with(kModel, "h_mm: 112.0, ", ""));
  expect_refused(RRR_CONTROLLER_BIN, {"--lcm-url", "memq://", "--model", missing}, missing,
                 {"chains[1].h_mm", "missing"});
  const std::string two = write("two.yaml", kModel.substr(0, kModel.rfind("  - ")));
  expect_refused(RRR_CONTROLLER_BIN, {"--lcm-url", "memq://", "--model", two}, two, {"chains", "exactly 3"});
  expect_refused(RRR_CONTROLLER_BIN, {"--lcm-url", "memq://", "--model", dir_ + "/absent.yaml"},
                 dir_ + "/absent.yaml", {"cannot open"});
}

TEST_F(BadFiles, VisionRefusesABadCameraFile) {
  const std::string nan = write("cam_nan.yaml", with(kCamera, "[ -0.05, 0.01, 0.,", "[ -0.05, 0.01, .nan,"));
  expect_refused(RRR_VISION_BIN, {"--lcm-url", "memq://", "--camera", nan, "--stage", good_stage_}, nan,
                 {"rrr-vision: error", "field 'distortion_coefficients' [2]: not finite"});
  const std::string neg = write("cam_neg.yaml", with(kCamera, "[ 2909.1,", "[ -2909.1,"));
  expect_refused(RRR_VISION_BIN, {"--lcm-url", "memq://", "--camera", neg}, neg,
                 {"field 'camera_matrix' [0][0]", "positive"});
  const std::string size = write("cam_size.yaml", with(kCamera, "rows: 5", "rows: 4"));
  expect_refused(RRR_VISION_BIN, {"--lcm-url", "memq://", "--camera", size}, size,
                 {"field 'distortion_coefficients'", "needs 4"});
  const std::string missing = write("cam_missing.yaml", with(kCamera, "image_height: 2048\n", ""));
  expect_refused(RRR_VISION_BIN, {"--lcm-url", "memq://", "--camera", missing}, missing,
                 {"field 'image_height': missing"});
  // The text that hung OpenCV's parser: refused at once, not a hang.
  const std::string hang = write("cam_hang.yaml", "%YAML:1.0\n    dt: d@'YAML-\n   :da-\ni:da-\ni1mt");
  expect_refused(RRR_VISION_BIN, {"--lcm-url", "memq://", "--camera", hang}, hang, {"field 'image_width': missing"});
}

TEST_F(BadFiles, VisionRefusesABadStageFile) {
  const std::string inf = write("st_inf.yaml", with(kStage, "-102.35, 0.", ".inf, 0."));
  expect_refused(RRR_VISION_BIN, {"--lcm-url", "memq://", "--camera", good_camera_, "--stage", inf}, inf,
                 {"rrr-vision: error", "field 'pixel_to_stage' [0][2]: not finite"});
  const std::string size = write("st_size.yaml", with(kStage, "rows: 3\n   cols: 2", "rows: 2\n   cols: 3"));
  expect_refused(RRR_VISION_BIN, {"--lcm-url", "memq://", "--stage", size}, size,
                 {"field 'marker_layout': is 2x3, expected Nx2"});
  const std::string missing = write("st_missing.yaml", kStage.substr(0, kStage.find("marker_layout")));
  expect_refused(RRR_VISION_BIN, {"--lcm-url", "memq://", "--stage", missing}, missing,
                 {"field 'marker_layout': missing"});
}

TEST_F(BadFiles, CliCommandsRefuseBadFiles) {
  const std::string model = write("neg.yaml", with(kModel, "d_mm: 400.0", "d_mm: -400.0"));
  const std::string in = write("in.csv", "0,0,0\n");
  for (const char* cmd : {"ik", "fk"})
    expect_refused(RRR_BIN, {cmd, "--model", model, "--in", in}, model, {"rrr: error", "chains[1].d_mm", "negative"});
  expect_refused(RRR_BIN, {"workspace", "--model", model}, model, {"chains[1].d_mm", "negative"});
  expect_refused(RRR_BIN, {"move", "0", "0", "0", "--sim", "--lcm-url", "memq://", "--model", model}, model,
                 {"chains[1].d_mm"});
  const std::string cam = write("cam.yaml", with(kCamera, "1023.5, 0., 2909.1", ".inf, 0., 2909.1"));
  const std::string st = write("st.yaml", with(kStage, "[ -9.5, -7.,", "[ -9.5, .nan,"));
  const std::string img = dir_ + "/frame.png";
  expect_refused(RRR_BIN, {"measure", "--camera", cam, "--stage", good_stage_, img}, cam,
                 {"rrr: error", "field 'camera_matrix' [0][2]: not finite"});
  expect_refused(RRR_BIN, {"measure", "--camera", good_camera_, "--stage", st, img}, st,
                 {"field 'marker_layout' [0][1]: not finite"});
  expect_refused(RRR_BIN, {"calibrate", "stage", "--camera", cam, "--plate", img, "--home", img, "--out",
                           dir_ + "/out.yaml", "--no-refine-distortion"},
                 cam, {"field 'camera_matrix' [0][2]"});
}

}  // namespace
