// No silent garbage (issue 13): the output edge (tools/finite.hpp, CsvWriter) refuses every
// non-finite number with a message naming where it would have gone.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include "tools/csv.hpp"
#include "tools/finite.hpp"

namespace rins {
namespace {

namespace fs = std::filesystem;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

fs::path test_dir() {
  const fs::path d = fs::path(RINS_BINARY_DIR) / "test_finite";
  fs::create_directories(d);
  return d;
}

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string found(std::string_view text) {
  const tools::NonFiniteToken t = tools::find_non_finite(text);
  return t ? std::string(text.substr(t.offset, t.length)) : std::string();
}

TEST(NonFiniteToken, FindsEverySpellingAsAToken) {
  EXPECT_EQ(found("nan"), "nan");
  EXPECT_EQ(found("v = -nan m/s"), "-nan");
  EXPECT_EQ(found("1,2,inf\n"), "inf");
  EXPECT_EQ(found("x (-inf)"), "-inf");
  EXPECT_EQ(found("NaN"), "NaN");
  EXPECT_EQ(found("  +Infinity,"), "+Infinity");
  EXPECT_EQ(found("a: .nan"), ".nan");
  EXPECT_EQ(found("b: [-.inf, 1]"), "-.inf");
  EXPECT_EQ(found("nan(0x8000000000000)"), "nan(0x8000000000000)");
  EXPECT_EQ(found("is nan."), "nan");
  EXPECT_EQ(found("INF|"), "INF");
}

TEST(NonFiniteToken, IgnoresWordsNumbersAndPaths) {
  for (const char* text : {"info", "infinite", "nanosecond", "banana", "Nan2", "_nan", "nan_", "x.nan", "/tmp/nan/x",
                           "out/inf", "nan/imu.csv", "nan.yaml", "C:\\nan\\x", "1e-5, 3.25", "minf", "inflation"})
    EXPECT_EQ(found(text), "") << text;
}

TEST(NonFiniteToken, PrintedTextNamesTheLine) {
  EXPECT_NO_THROW(tools::check_printed_text("a 1.5\nb 2\n", "result"));
  try {
    tools::check_printed_text("a 1.5\nb    -nan deg/h\n", "the printed result");
    FAIL() << "no throw";
  } catch (const tools::NumericalError& e) {
    EXPECT_STREQ(e.what(),
                 "the printed result, line 2: non-finite number '-nan' in: b    -nan deg/h (a non-finite number is never "
                 "printed)");
  }
  const std::string name = "nan";  // a scenario may be named so: text the user gave is not looked into
  EXPECT_NO_THROW(tools::check_printed_text("consistency of nan: 20 runs\n", "result", {&name, 1}));
  EXPECT_THROW(tools::check_printed_text("consistency of nan: inf runs\n", "result", {&name, 1}),
               tools::NumericalError);
}

TEST(NonFiniteToken, YamlPlainScalarsOnly) {
  EXPECT_NO_THROW(tools::check_yaml_text("a: 1\nb: [1, 2e-300, -3]\nname: nan\ndescription: inf\nc: 'nan'\n", "f.yaml"));
  try {
    tools::check_yaml_text("# t = 3\nprior:\n  gyro:\n    bias_deg_per_h: [0, nan, 0]\n", "DIR/calibration.yaml");
    FAIL() << "no throw";
  } catch (const tools::NumericalError& e) {
    EXPECT_STREQ(e.what(),
                 "DIR/calibration.yaml:4: prior.gyro.bias_deg_per_h[1]: non-finite number 'nan' (a non-finite number "
                 "is never written)");
  }
  EXPECT_THROW(tools::check_yaml_text("a: {b: -inf}\n", "f.yaml"), tools::NumericalError);
  EXPECT_THROW(tools::check_yaml_text("a: .NaN\n", "f.yaml"), tools::NumericalError);
}

TEST(CsvWriter, RefusesANonFiniteValueNamingFileColumnAndTime) {
  const fs::path dir = test_dir();
  const fs::path temp = dir / ".nav.csv.tmp.12345";  // a temporary of an output folder: named as the final file
  {
    tools::CsvWriter w(temp.string(), {"t", "v_e", "v_n"});
    const double good[] = {0.0, 1.0, 2.0};
    w.write_row(good);
    const double bad[] = {0.05, 1.0, kNan};
    try {
      w.write_row(bad);
      FAIL() << "no throw";
    } catch (const tools::NumericalError& e) {
      EXPECT_EQ(std::string(e.what()), (dir / "nav.csv").string() +
                                           ": column 'v_n' would be nan in row 2 (t = 0.05): a non-finite number is "
                                           "never written");
    }
    const double inf_time[] = {-kInf, 1.0, 2.0};
    EXPECT_THROW(w.write_row(inf_time), tools::NumericalError);
    w.close();
  }
  EXPECT_EQ(read(temp), "t,v_e,v_n\n0,1,2\n");  // nothing of the refused rows
}

TEST(CsvWriter, CellsAreNumbersTextsOrEmpty) {
  const fs::path path = test_dir() / "cells.csv";
  {
    tools::CsvWriter w(path.string(), {"name", "value", "note"});
    w.write_cells({"dbeta_ax", 1.5, tools::CsvCell()});
    w.write_cells({"a, \"b\"", -0.25, "ok"});
    try {
      w.write_cells({"lever", kInf, "x"});
      FAIL() << "no throw";
    } catch (const tools::NumericalError& e) {
      EXPECT_EQ(std::string(e.what()), path.string() +
                                           ": column 'value' would be inf in row 3 (name = lever): a non-finite "
                                           "number is never written");
    }
    w.close();
  }
  EXPECT_EQ(read(path), "name,value,note\ndbeta_ax,1.5,\n\"a, \"\"b\"\"\",-0.25,ok\n");
}

TEST(Finite, Parameters) {
  models::ImuParameters p;
  EXPECT_NO_THROW(tools::check_finite(p, "the estimate"));
  p.lever_arm[1].z() = kNan;
  try {
    tools::check_finite(p, "the estimate");
    FAIL() << "no throw";
  } catch (const tools::NumericalError& e) {
    EXPECT_STREQ(e.what(), "the estimate: lever arm of the y accelerometer[2] is nan");
  }
  p = {};
  p.install.beta_ay = -kInf;
  EXPECT_THROW(tools::check_finite(p, "x"), tools::NumericalError);
}

TEST(Finite, NavigationState) {
  nav::NavState x;
  x.position = {0.7, 2.0, 50.0};
  x.v_n = {1.0, -2.0, 0.5};
  EXPECT_EQ(tools::nav_state_problem(x), "");
  x.v_n = {999.0, 0.0, 0.0};
  EXPECT_EQ(tools::nav_state_problem(x), "");
  x.v_n = {800.0, 0.0, -800.0};
  EXPECT_EQ(tools::nav_state_problem(x),
            "the speed 1131.4 m/s is beyond the 1000 m/s a base at rest can reach: the solution has diverged");
  x.v_n = {0.0, kNan, 0.0};
  EXPECT_EQ(tools::nav_state_problem(x), "the velocity is not finite (0, nan, 0 m/s ENU)");
  x.v_n.setZero();
  x.q_s_n.w() = kNan;
  EXPECT_EQ(tools::nav_state_problem(x), "the attitude quaternion is not finite");
  x.q_s_n.setIdentity();
  x.position.height_m = kInf;
  EXPECT_EQ(tools::nav_state_problem(x), "the position is not finite");
}

TEST(Finite, ShownPath) {
  EXPECT_EQ(tools::shown_path("out/cal/.states.csv.tmp.4242"), "out/cal/states.csv");
  EXPECT_EQ(tools::shown_path(".imu.csv.tmp.7"), "imu.csv");
  for (const char* p : {"out/cal/states.csv", "out/.hidden", "out/.a.tmp.", "out/.a.tmp.12x", "data/imu.csv.tmp.3"})
    EXPECT_EQ(tools::shown_path(p), p);
}

}  // namespace
}  // namespace rins
