// The site library: each refusal names the file, the dotted key and the allowed range; the
// command line wins over the site, which wins over the built-in default; relative paths are the
// site file's folder's; the state folder's writes keep the old file until the new one is whole,
// and the previous one after; `identified` is the state folder's model or an error saying how to
// make it. Everything in a scratch folder under /tmp.
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "rrr/site/site.hpp"
#include "rrr/site/site_options.hpp"

namespace fs = std::filesystem;
using rrr::site::Site;
using rrr::site::SiteError;

namespace {

class SiteTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/rrr_site_test_XXXXXX";
    dir_ = mkdtemp(tmpl);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) const {
    const std::string p = dir_ + "/" + name;
    fs::create_directories(fs::path(p).parent_path());
    std::ofstream(p) << text;
    return p;
  }
  static std::string read(const std::string& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  // The message of the refusal of `yaml` as site.yaml; "" if it was accepted.
  std::string refusal(const std::string& yaml) const {
    try {
      rrr::site::load_site(write("site.yaml", yaml));
    } catch (const SiteError& e) {
      return e.what();
    }
    return "";
  }
  std::string dir_;
};

// Each refusal: the file, the key, what is wrong and the allowed range, in that order.
struct Refusal {
  const char* yaml;
  const char* key;
  const char* what;
  const char* allowed;
};

TEST_F(SiteTest, EachRefusalNamesTheFileTheKeyAndTheAllowedRange) {
  const Refusal cases[] = {
      {"lcmm:\n  url: memq://\n", "lcmm", "unknown key", "lcm, camera, stage, control, firmware, realtime, state_dir"},
      {"camera:\n  exposure: 5\n", "camera.exposure", "unknown key", "source, exposure_us, gain"},
      {"realtime:\n  controller:\n    priority: 5\n", "realtime.controller.priority", "unknown key",
       "cpu, rt_priority, lock_memory"},
      {"realtime:\n  controler: {}\n", "realtime.controler", "unknown key", "vision, controller, stage, serial-bridge"},
      {"camera:\n  exposure_us: 5\n  exposure_us: 6\n", "camera.exposure_us", "given twice", "each key once"},
      {"camera: 5\n", "camera", "not a section", "a mapping of source"},
      {"camera:\n  exposure_us: fast\n", "camera.exposure_us", "'fast' is not a number", "a number > 0, us"},
      {"camera:\n  exposure_us: [1, 2]\n", "camera.exposure_us", "not a single value", "a number > 0, us"},
      {"camera:\n  exposure_us: -5\n", "camera.exposure_us", "-5 is out of range", "a number > 0, us"},
      {"camera:\n  exposure_us: 0\n", "camera.exposure_us", "0 is out of range", "a number > 0, us"},
      {"camera:\n  gain: -1\n", "camera.gain", "-1 is out of range", "a number >= 0"},
      {"camera:\n  frame_rate_hz: .nan\n", "camera.frame_rate_hz", "is not a number", "a number > 0, Hz"},
      {"camera:\n  preview_hz: 31\n", "camera.preview_hz", "31 is out of range", "a number 0..30, Hz"},
      {"camera:\n  preview_hz: -1\n", "camera.preview_hz", "-1 is out of range", "a number 0..30, Hz"},
      {"camera:\n  source: usb\n", "camera.source", "'usb' is not a camera source", "synthetic, aravis:ID"},
      {"camera:\n  source: 'aravis:'\n", "camera.source", "is not a camera source", "aravis:ID"},
      {"lcm:\n  url: 239.255.76.67:7667\n", "lcm.url", "is not an LCM URL", "udpm://ADDR:PORT?ttl=0, memq://"},
      {"firmware:\n  baud: 12345\n", "firmware.baud", "12345 is not a rate the serial bridge can open",
       "9600, 19200, 38400"},
      {"firmware:\n  baud: 115200.5\n", "firmware.baud", "'115200.5' is not an integer", "4000000"},
      {"firmware:\n  baud: -9600\n", "firmware.baud", "-9600 is out of range", "9600"},
      {"realtime:\n  stage:\n    rt_priority: 100\n", "realtime.stage.rt_priority", "100 is out of range",
       "0 (SCHED_OTHER) to 99 (SCHED_FIFO)"},
      {"realtime:\n  stage:\n    rt_priority: -1\n", "realtime.stage.rt_priority", "-1 is out of range", "0 (SCHED_OTHER)"},
      {"realtime:\n  vision:\n    cpu: -2\n", "realtime.vision.cpu", "-2 is out of range", "-1 (not pinned) to 1023"},
      {"realtime:\n  vision:\n    lock_memory: maybe\n", "realtime.vision.lock_memory", "'maybe' is not true or false",
       "true or false"},
      {"camera:\n  calibration: missing.yaml\n", "camera.calibration", "no file '", "an existing file (relative to "},
      {"stage:\n  calibration: /nowhere/stage.yaml\n", "stage.calibration", "no file '/nowhere/stage.yaml'",
       "an existing file"},
      {"control:\n  model: modified-9\n", "control.model", "no file '", "theoretical, modified-1"},
      {"state_dir: ''\n", "state_dir", "empty", "a folder"},
  };
  const std::string file = dir_ + "/site.yaml";
  for (const Refusal& c : cases) {
    const std::string e = refusal(c.yaml);
    SCOPED_TRACE(c.yaml);
    ASSERT_FALSE(e.empty()) << "accepted";
    EXPECT_EQ(e.rfind(file + ": " + c.key + ": ", 0), 0u) << e;
    EXPECT_NE(e.find(c.what), std::string::npos) << e;
    EXPECT_NE(e.find("(allowed: "), std::string::npos) << e;
    EXPECT_NE(e.find(c.allowed, e.find("(allowed: ")), std::string::npos) << e;
  }
}

TEST_F(SiteTest, AGoodFileIsReadWholeAndAnEmptyOneIsEveryDefault) {
  write("cal/camera.yaml", "%YAML:1.0\n");
  write("stage.yaml", "%YAML:1.0\n");
  const Site s = rrr::site::load_site(write("site.yaml", R"(lcm:
  url: memq://
camera:
  source: aravis:Fake-1
  exposure_us: 2500
  gain: 0
  frame_rate_hz: 40
  preview_hz: 2.5
  calibration: cal/camera.yaml
stage:
  calibration: ./stage.yaml
control:
  model: modified-2
firmware:
  device: /dev/ttyACM0
  baud: 1000000
realtime:
  controller: {cpu: 0, rt_priority: 30, lock_memory: true}
  vision: {}
state_dir: state
)"));
  EXPECT_EQ(s.lcm_url, "memq://");
  EXPECT_EQ(s.camera_source, "aravis:Fake-1");
  EXPECT_EQ(*s.exposure_us, 2500);
  EXPECT_EQ(*s.gain, 0);
  EXPECT_EQ(*s.frame_rate_hz, 40);
  EXPECT_EQ(*s.preview_hz, 2.5);
  // Relative paths are the site file's folder's.
  EXPECT_EQ(s.camera_file, dir_ + "/cal/camera.yaml");
  EXPECT_EQ(s.stage_file, dir_ + "/stage.yaml");
  EXPECT_EQ(s.state_dir, dir_ + "/state");
  EXPECT_EQ(s.control_model, "modified-2");
  EXPECT_EQ(s.serial_baud, 1000000);
  EXPECT_EQ(*s.realtime.at("controller").rt_priority, 30);
  EXPECT_TRUE(*s.realtime.at("controller").lock_memory);
  EXPECT_FALSE(s.realtime.at("vision").cpu);
  EXPECT_TRUE(s.from_file("camera.gain"));

  const Site e = rrr::site::load_site(write("empty.yaml", ""));
  EXPECT_EQ(e.lcm_url, "udpm://239.255.76.67:7667?ttl=0");
  EXPECT_EQ(e.state_dir, "/var/lib/rrr");
  EXPECT_EQ(e.control_model, "theoretical");
  EXPECT_TRUE(e.given.empty());
}

TEST_F(SiteTest, ANamedSiteFileThatIsMissingIsAnErrorTheDefaultOneIsNot) {
  const std::string missing = dir_ + "/nothere.yaml";
  try {
    rrr::site::find_site(missing);
    FAIL() << "a missing --site file was accepted";
  } catch (const SiteError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(missing + ": cannot read", 0), 0u) << e.what();
  }
  setenv("RRR_SITE", missing.c_str(), 1);
  EXPECT_THROW(rrr::site::find_site(""), SiteError);
  setenv("RRR_SITE", "none", 1);
  EXPECT_EQ(rrr::site::find_site("").path, "");
  unsetenv("RRR_SITE");
  EXPECT_EQ(rrr::site::default_site_path(), "/etc/rrr/site.yaml");
  if (!fs::exists("/etc/rrr/site.yaml")) {
    EXPECT_EQ(rrr::site::find_site("").path, "");
  }
}

// The command line wins; the site fills what it does not give; what the site does not give keeps
// the option's own default.
TEST_F(SiteTest, CommandLineOverSiteOverDefault) {
  const Site s = rrr::site::load_site(write("site.yaml", "lcm:\n  url: memq://\nfirmware:\n  baud: 115200\n"
                                                         "realtime:\n  controller:\n    rt_priority: 7\n"));
  auto parse = [&](std::vector<std::string> args) {
    CLI::App app{"t"};
    auto v = std::make_shared<std::tuple<std::string, int, int, std::string>>("udpm://default", 4000000, 0, "keep");
    app.add_option("--lcm-url", std::get<0>(*v));
    app.add_option("--baud", std::get<1>(*v));
    app.add_option("--rt-priority", std::get<2>(*v))->check(CLI::Range(0, 99));
    app.add_option("--device", std::get<3>(*v));
    std::vector<char*> argv = {const_cast<char*>("t")};
    for (auto& a : args) argv.push_back(a.data());
    app.parse(static_cast<int>(argv.size()), argv.data());
    rrr::site::fill_options(app, s,
                            {{"--lcm-url", "lcm.url"}, {"--baud", "firmware.baud"},
                             {"--rt-priority", "realtime.controller.rt_priority"}, {"--device", "firmware.device"}});
    return *v;
  };
  const auto from_site = parse({});
  EXPECT_EQ(std::get<0>(from_site), "memq://");
  EXPECT_EQ(std::get<1>(from_site), 115200);
  EXPECT_EQ(std::get<2>(from_site), 7);
  EXPECT_EQ(std::get<3>(from_site), "keep");  // not in the file: the option's default
  const auto given = parse({"--lcm-url", "memq://?cli", "--baud", "9600", "--rt-priority", "0"});
  EXPECT_EQ(std::get<0>(given), "memq://?cli");
  EXPECT_EQ(std::get<1>(given), 9600);
  EXPECT_EQ(std::get<2>(given), 0);
}

TEST_F(SiteTest, IdentifiedIsTheStateFoldersModelOrSaysHowToMakeIt) {
  const std::string site = write("site.yaml", "control:\n  model: identified\nstate_dir: state\n");
  const Site s = rrr::site::load_site(site);
  EXPECT_EQ(s.control_model, "identified");
  try {
    rrr::site::resolve_model(s, "identified", "control.model");
    FAIL() << "no identified model yet, and none refused";
  } catch (const SiteError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind(site + ": control.model: ", 0), 0u) << m;
    EXPECT_NE(m.find(dir_ + "/state/models/identified.yaml"), std::string::npos) << m;
    EXPECT_NE(m.find("rrr calibrate kinematics"), std::string::npos) << m;
  }
  rrr::site::store_state_file(rrr::site::identified_model_path(s), "name: x\n");
  EXPECT_EQ(rrr::site::resolve_model(s, "identified", "control.model"), dir_ + "/state/models/identified.yaml");
  EXPECT_EQ(rrr::site::resolve_model(s, "modified-1", "control.model"), "modified-1");
}

TEST_F(SiteTest, AStoredFileKeepsThePreviousVersion) {
  const std::string p = dir_ + "/state/calibration/stage.yaml";
  rrr::site::store_state_file(p, "one\n");
  EXPECT_EQ(read(p), "one\n");
  EXPECT_FALSE(fs::exists(p + ".prev"));
  rrr::site::store_state_file(p, "two\n");
  rrr::site::store_state_file(p, "three\n");
  EXPECT_EQ(read(p), "three\n");
  EXPECT_EQ(read(p + ".prev"), "two\n");
  for (const auto& e : fs::directory_iterator(fs::path(p).parent_path())) {
    EXPECT_EQ(e.path().string().find(".partial"), std::string::npos) << "a temporary left: " << e.path();
  }
}

// A write that fails between the temporary and the rename (here: the temporary's name is taken
// by a folder, as a crash's leftover could be) leaves the old file whole and in place.
TEST_F(SiteTest, AWriteThatFailsBeforeTheRenameLeavesTheOldFile) {
  const std::string p = dir_ + "/state/models/identified.yaml";
  rrr::site::store_state_file(p, "old\n");
  fs::create_directories(p + ".partial");
  EXPECT_THROW(rrr::site::store_state_file(p, "new\n"), std::runtime_error);
  EXPECT_EQ(read(p), "old\n");
  fs::remove_all(p + ".partial");
  // A read-only folder (for a user without CAP_DAC_OVERRIDE; root writes through it).
  if (geteuid() != 0) {
    chmod((dir_ + "/state/models").c_str(), 0555);
    EXPECT_THROW(rrr::site::store_state_file(p, "new\n"), std::runtime_error);
    chmod((dir_ + "/state/models").c_str(), 0755);
    EXPECT_EQ(read(p), "old\n");
  }
}

TEST_F(SiteTest, StoredCalibrationsAreTheStateFolders) {
  const Site s = rrr::site::load_site(
      write("site.yaml", "camera:\n  calibration: stored\nstage:\n  calibration: stored\nstate_dir: /srv/rrr\n"));
  EXPECT_EQ(s.camera_file, "/srv/rrr/calibration/camera.yaml");
  EXPECT_EQ(s.stage_file, "/srv/rrr/calibration/stage.yaml");
  EXPECT_NE(rrr::site::describe(s).find("camera.calibration = /srv/rrr/calibration/camera.yaml  (file "),
            std::string::npos)
      << rrr::site::describe(s);
  EXPECT_NE(rrr::site::describe(s).find("lcm.url = udpm://239.255.76.67:7667?ttl=0  (default)"), std::string::npos);
}

}  // namespace

namespace {

// The example a lab installs as /etc/rrr/site.yaml is a site this library accepts, and says what
// the processes' own defaults are.
TEST(SiteExample, TheShippedExampleIsAcceptedWithTheProcessesDefaults) {
  const Site s = rrr::site::load_site(RRR_SOURCE_DIR "/packaging/site.yaml.example");
  EXPECT_EQ(s.lcm_url, "udpm://239.255.76.67:7667?ttl=0");
  EXPECT_EQ(s.state_dir, "/var/lib/rrr");
  EXPECT_EQ(*s.realtime.at("controller").rt_priority, 30);
  EXPECT_EQ(*s.realtime.at("stage").rt_priority, 20);
  EXPECT_EQ(*s.realtime.at("vision").cpu, 1);
}

}  // namespace
