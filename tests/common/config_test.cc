// Tests of common/config: validated loading (every error kind with its exact file:line:column:
// key path), nested maps, sequences, and the emit -> load round trip.
#include "common/config/config.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "common/config/writer.h"

namespace kestrel::config {
namespace {

using std::chrono::milliseconds;
using std::chrono::nanoseconds;

// The error message thrown by f, or "" when nothing is thrown.
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

Reader reader_of(const std::string& text, const std::string& name = "t.yaml") {
  return load_string(text, name).reader();
}

enum class Wind { kCalm, kFan, kGusty };
const EnumNames<Wind> kWindNames = {
    {"calm", Wind::kCalm}, {"fan", Wind::kFan}, {"gusty", Wind::kGusty}};

TEST(ConfigLoad, AllValueKinds) {
  Reader r = reader_of(R"(
mass_kg: 2.9
motors: 4
armed: false
name: "m100"
plain_name: kestrel
wind: fan
inertia_kgm2: [0.03, 0.03, 0.05]
gains: [[1, 0], [0, 2.5]]
samples: [1.5, -2, .inf]
tags: [a, "b c"]
period_s: 0.02
timeout_s: 1.5e-9
any_length: [1, 2, 3, 4, 5]
)");
  EXPECT_EQ(r.required<double>("mass_kg", Range{0.1, 20.0}), 2.9);
  EXPECT_EQ(r.required<int>("motors", Range{1, 8}), 4);
  EXPECT_FALSE(r.required<bool>("armed"));
  EXPECT_EQ(r.required<std::string>("name"), "m100");
  EXPECT_EQ(r.required<std::string>("plain_name", OneOf{{"kestrel", "other"}}), "kestrel");
  EXPECT_EQ(r.required_enum("wind", kWindNames), Wind::kFan);
  EXPECT_EQ(r.required<Eigen::Vector3d>("inertia_kgm2", Range::greater_than(0.0)),
            Eigen::Vector3d(0.03, 0.03, 0.05));
  Eigen::Matrix2d gains;
  gains << 1, 0, 0, 2.5;
  EXPECT_EQ(r.required<Eigen::Matrix2d>("gains"), gains);
  const auto samples = r.required<std::vector<double>>("samples");
  ASSERT_EQ(samples.size(), 3u);
  EXPECT_EQ(samples[1], -2.0);
  EXPECT_TRUE(std::isinf(samples[2]));
  EXPECT_EQ(r.required<std::vector<std::string>>("tags"), (std::vector<std::string>{"a", "b c"}));
  EXPECT_EQ(r.required<milliseconds>("period_s"), milliseconds(20));
  EXPECT_EQ(r.required<nanoseconds>("timeout_s").count(), 2);  // rounded to the tick
  EXPECT_EQ(r.required<Eigen::VectorXd>("any_length").size(), 5);
  EXPECT_EQ(r.optional<double>("absent_m", 7.0), 7.0);
  EXPECT_EQ(r.optional_enum("absent_wind", Wind::kGusty, kWindNames), Wind::kGusty);
  EXPECT_NO_THROW(r.finish());
}

TEST(ConfigLoad, NestedMapsAndSequences) {
  Reader r = reader_of(R"(vehicle:
  mass_kg: 3.0
  inner_loop:
    tau_roll_s: 0.2
waypoints:
  - x_m: 1
    y_m: 2
  - x_m: 3
    y_m: 4
)");
  Reader vehicle = r.child("vehicle");
  EXPECT_EQ(vehicle.path(), "vehicle");
  EXPECT_EQ(vehicle.required<double>("mass_kg"), 3.0);
  Reader inner = vehicle.child("inner_loop");
  EXPECT_EQ(inner.path(), "vehicle.inner_loop");
  EXPECT_EQ(inner.required<double>("tau_roll_s"), 0.2);
  std::vector<Reader> wps = r.child_list("waypoints");
  ASSERT_EQ(wps.size(), 2u);
  EXPECT_EQ(wps[1].path(), "waypoints[1]");
  EXPECT_EQ(wps[1].required<double>("y_m"), 4.0);
  EXPECT_EQ(wps[0].required<double>("x_m"), 1.0);
  // wps[0].y_m and wps[1].x_m were never read.
  EXPECT_EQ(error_of([&] { r.finish(); }),
            "t.yaml:7:5: waypoints[0].y_m: unknown key\n"
            "t.yaml:8:5: waypoints[1].x_m: unknown key");
  wps[0].required<double>("y_m");
  wps[1].required<double>("x_m");
  EXPECT_NO_THROW(r.finish());
  // Taking a child again gives the same reader state.
  r.child("vehicle").child("inner_loop");
  r.child_list("waypoints");
  EXPECT_NO_THROW(r.finish());
  // Optional children and lists default to empty.
  Reader opt = r.optional_child("safety");
  EXPECT_EQ(opt.optional<double>("geofence_m", 50.0), 50.0);
  EXPECT_TRUE(r.child_list("segments", false).empty());
  EXPECT_EQ(r.keys(), (std::vector<std::string>{"vehicle", "waypoints"}));
}

TEST(ConfigErrors, TheBriefsExample) {
  // mass_kg on line 12, column 3.
  const std::string text =
      "# vehicle parameters\n"
      "\n\n\n\n\n\n\n\n\n"
      "vehicle:\n"
      "  mass_kg: 0.0\n";
  Reader r = reader_of(text, "vehicle.yaml");
  Reader v = r.child("vehicle");
  try {
    v.required<double>("mass_kg", Range{0.1, 20});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "vehicle.yaml:12:3: vehicle.mass_kg: 0.0 is out of range [0.1, 20]");
    EXPECT_EQ(e.file(), "vehicle.yaml");
    EXPECT_EQ(e.line(), 12);
    EXPECT_EQ(e.column(), 3);
    EXPECT_EQ(e.key_path(), "vehicle.mass_kg");
    EXPECT_EQ(e.detail(), "0.0 is out of range [0.1, 20]");
  }
}

TEST(ConfigErrors, MissingKey) {
  EXPECT_EQ(error_of([] { reader_of("a: 1\n").required<double>("mass_kg"); }),
            "t.yaml:1:1: mass_kg: missing required key");
  EXPECT_EQ(error_of([] {
              reader_of("x: 1\nvehicle:\n  a: 1\n").child("vehicle").required<int>("motors");
            }),
            "t.yaml:2:1: vehicle.motors: missing required key (in the map 'vehicle')");
  EXPECT_EQ(error_of([] { reader_of("a: 1\n").child("inner_loop"); }),
            "t.yaml:1:1: inner_loop: missing required key");
  // An empty document is an empty map.
  EXPECT_EQ(error_of([] { reader_of("").required<bool>("armed"); }),
            "t.yaml:1:1: armed: missing required key");
  EXPECT_EQ(reader_of("# only a comment\n").optional<int>("n", 3), 3);
}

TEST(ConfigErrors, UnknownKeysWithLinesAndSuggestions) {
  Reader r = reader_of("mass_kg: 1\nmas_kgg: 2\nvehicle:\n  motors: 4\n  colour: red\n");
  r.required<double>("mass_kg");
  r.optional<double>("max_kg", 5.0);
  Reader v = r.child("vehicle");
  v.required<int>("motors");
  v.optional<std::string>("color", "white");
  // The child's own finish() sees its keys only.
  EXPECT_EQ(error_of([&] { v.finish(); }),
            "t.yaml:5:3: vehicle.colour: unknown key (did you mean 'color'?)");
  // The root's finish() sees its children too, in file order.
  try {
    r.finish();
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(),
                 "t.yaml:2:1: mas_kgg: unknown key (did you mean 'max_kg'?)\n"
                 "t.yaml:5:3: vehicle.colour: unknown key (did you mean 'color'?)");
    EXPECT_EQ(e.line(), 2);
    EXPECT_EQ(e.key_path(), "mas_kgg");
  }
  // No suggestion when nothing is close.
  Reader s = reader_of("zzz: 1\n");
  s.optional<int>("motors", 4);
  EXPECT_EQ(error_of([&] { s.finish(); }), "t.yaml:1:1: zzz: unknown key");
}

TEST(ConfigErrors, WrongTypes) {
  auto err = [](const std::string& text, auto read) {
    return error_of([&] {
      Reader r = reader_of(text);
      read(r);
    });
  };
  EXPECT_EQ(err("  mass_kg: heavy\n", [](Reader& r) { r.required<double>("mass_kg"); }),
            "t.yaml:1:3: mass_kg: expected a number, got 'heavy'");
  EXPECT_EQ(err("mass_kg: \"1.5\"\n", [](Reader& r) { r.required<double>("mass_kg"); }),
            "t.yaml:1:1: mass_kg: expected a number, got the quoted string \"1.5\"");
  EXPECT_EQ(err("mass_kg:\n  a: 1\n", [](Reader& r) { r.required<double>("mass_kg"); }),
            "t.yaml:1:1: mass_kg: expected a number, got a map");
  EXPECT_EQ(err("mass_kg:\n", [](Reader& r) { r.required<double>("mass_kg"); }),
            "t.yaml:1:1: mass_kg: expected a number, got nothing");
  EXPECT_EQ(err("mass_kg: inf\n", [](Reader& r) { r.required<double>("mass_kg"); }),
            "t.yaml:1:1: mass_kg: expected a number, got 'inf'");
  EXPECT_EQ(err("motors: 2.5\n", [](Reader& r) { r.required<int>("motors"); }),
            "t.yaml:1:1: motors: expected an integer, got '2.5'");
  EXPECT_EQ(err("motors: 300\n", [](Reader& r) { r.required<std::uint8_t>("motors"); }),
            "t.yaml:1:1: motors: 300 is out of range [0, 255] of the integer type");
  EXPECT_EQ(err("motors: -1\n", [](Reader& r) { r.required<unsigned>("motors"); }),
            "t.yaml:1:1: motors: -1 is out of range [0, 4294967295] of the integer type");
  EXPECT_EQ(err("armed: yes\n", [](Reader& r) { r.required<bool>("armed"); }),
            "t.yaml:1:1: armed: expected true or false, got 'yes'");
  EXPECT_EQ(err("name: [a]\n", [](Reader& r) { r.required<std::string>("name"); }),
            "t.yaml:1:1: name: expected a string, got a sequence");
  EXPECT_EQ(err("g: [1, 2]\n", [](Reader& r) { r.required<Eigen::Vector3d>("g"); }),
            "t.yaml:1:1: g: expected a sequence of 3 numbers, got 2 elements");
  EXPECT_EQ(err("g: [1, x, 3]\n", [](Reader& r) { r.required<Eigen::Vector3d>("g"); }),
            "t.yaml:1:8: g[1]: expected a number, got 'x'");
  EXPECT_EQ(err("g:\n  - [1, 2]\n  - [3]\n", [](Reader& r) { r.required<Eigen::Matrix2d>("g"); }),
            "t.yaml:3:5: g[1]: expected a row of 2 numbers, got 1 elements");
  EXPECT_EQ(err("v:\n  - 1\n  - true\n", [](Reader& r) { r.required<std::vector<double>>("v"); }),
            "t.yaml:3:5: v[1]: expected a number, got 'true'");
  EXPECT_EQ(err("v: 3\n", [](Reader& r) { r.required<std::vector<double>>("v"); }),
            "t.yaml:1:1: v: expected a sequence, got '3'");
  EXPECT_EQ(err("wind: storm\n", [](Reader& r) { r.required_enum("wind", kWindNames); }),
            "t.yaml:1:1: wind: 'storm' is not one of: calm, fan, gusty");
  EXPECT_EQ(err("vehicle: 3\n", [](Reader& r) { r.child("vehicle"); }),
            "t.yaml:1:1: vehicle: expected a map, got '3'");
  EXPECT_EQ(err("wps: {a: 1}\n", [](Reader& r) { r.child_list("wps"); }),
            "t.yaml:1:1: wps: expected a sequence of maps, got a map");
  EXPECT_EQ(err("wps:\n  - 3\n", [](Reader& r) { r.child_list("wps"); }),
            "t.yaml:2:5: wps[0]: expected a map, got '3'");
}

TEST(ConfigErrors, OutOfRangeAndNaN) {
  auto err = [](const std::string& text, auto read) {
    return error_of([&] {
      Reader r = reader_of(text);
      read(r);
    });
  };
  EXPECT_EQ(err("mass_kg: .nan\n",
                [](Reader& r) {
                  r.required<double>("mass_kg", Range{0.1, 20});
                }),
            "t.yaml:1:1: mass_kg: .nan is out of range [0.1, 20] (NaN is never in range)");
  EXPECT_EQ(err("k: 0\n", [](Reader& r) { r.required<double>("k", Range::greater_than(0)); }),
            "t.yaml:1:1: k: 0 is out of range (0, inf)");
  EXPECT_EQ(err("k: -.inf\n", [](Reader& r) { r.required<double>("k", Range::at_least(-5)); }),
            "t.yaml:1:1: k: -.inf is out of range [-5, inf)");
  EXPECT_EQ(err("n: 9\n",
                [](Reader& r) {
                  r.required<int>("n", Range{1, 8});
                }),
            "t.yaml:1:1: n: 9 is out of range [1, 8]");
  EXPECT_EQ(err("g: [1, 2, -3]\n",
                [](Reader& r) { r.required<Eigen::Vector3d>("g", Range::at_least(0)); }),
            "t.yaml:1:11: g[2]: -3 is out of range [0, inf)");
  EXPECT_EQ(err("v: [1, .nan]\n", [](Reader& r) { r.required<std::vector<float>>("v", Range{}); }),
            "t.yaml:1:8: v[1]: .nan is out of range (-inf, inf) (NaN is never in range)");
  EXPECT_EQ(err("period_s: 0\n",
                [](Reader& r) { r.required<milliseconds>("period_s", Range::greater_than(0)); }),
            "t.yaml:1:1: period_s: 0 is out of range (0, inf)");
  EXPECT_EQ(err("t_s: 1e30\n", [](Reader& r) { r.required<nanoseconds>("t_s"); }),
            "t.yaml:1:1: t_s: duration 1e30 s is not finite or too long");
  EXPECT_EQ(err("mode: fast\n",
                [](Reader& r) {
                  r.optional<std::string>("mode", "slow", OneOf{{"slow", "safe"}});
                }),
            "t.yaml:1:1: mode: 'fast' is not one of: slow, safe");
  // Bounds are inclusive unless open; NaN passes only without a Range.
  Reader r = reader_of("a: 0.1\nb: 20\nc: .nan\n");
  EXPECT_EQ(r.required<double>("a", Range{0.1, 20}), 0.1);
  EXPECT_EQ(r.required<double>("b", Range{0.1, 20}), 20.0);
  EXPECT_TRUE(std::isnan(r.required<double>("c")));
}

TEST(ConfigErrors, DuplicateKeysSyntaxAndFiles) {
  EXPECT_EQ(error_of([] { reader_of("a: 1\nb: 2\na: 3\n"); }),
            "t.yaml:3:1: a: duplicate key (first at line 1)");
  EXPECT_EQ(error_of([] { reader_of("v:\n  x: 1\n  x: 2\n").child("v"); }),
            "t.yaml:3:3: v.x: duplicate key (first at line 2)");
  const std::string syntax = error_of([] { load_string("a: [1, 2\nb: 3\n", "bad.yaml"); });
  EXPECT_EQ(syntax.rfind("bad.yaml:2:", 0), 0u) << syntax;
  EXPECT_NE(syntax.find("invalid YAML"), std::string::npos) << syntax;
  EXPECT_EQ(error_of([] { reader_of("- 1\n- 2\n"); }),
            "t.yaml:1:1: expected a map, got a sequence");
  EXPECT_EQ(error_of([] { load_file("/nonexistent/kestrel.yaml"); }),
            "/nonexistent/kestrel.yaml: cannot open the file");
}

TEST(ConfigErrors, CustomErrorAtKey) {
  Reader r = reader_of("min_s: 2\n  \nmax_s: 1\n");
  const double lo = r.required<double>("min_s");
  const double hi = r.required<double>("max_s");
  ASSERT_LT(hi, lo);
  EXPECT_STREQ(r.error("max_s", "must be larger than min_s").what(),
               "t.yaml:3:1: max_s: must be larger than min_s");
  EXPECT_STREQ(r.error("absent", "needed when max_s is set").what(),
               "t.yaml:1:1: absent: needed when max_s is set");
}

TEST(ConfigLoad, FromARealFile) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "kestrel_config_test";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "vehicle.yaml").string();
  {
    std::ofstream out(path);
    out << "vehicle:\n  mass_kg: 2.5\n  extra: 1\n";
  }
  Node n = load_file(path);
  EXPECT_EQ(n.file(), path);
  Reader r = n.reader();
  EXPECT_EQ(r.child("vehicle").required<double>("mass_kg"), 2.5);
  EXPECT_EQ(error_of([&] { r.finish(); }), path + ":3:3: vehicle.extra: unknown key");
  std::filesystem::remove_all(dir);
}

// An options struct that loads, validates and prints itself, as the project's will.
struct Waypoint {
  Eigen::Vector3d p_w_m = Eigen::Vector3d::Zero();
  milliseconds hold{0};
  static Waypoint load(Reader r) {
    Waypoint w;
    w.p_w_m = r.required<Eigen::Vector3d>("p_w_m");
    w.hold = r.optional<milliseconds>("hold_s", w.hold, Range::at_least(0));
    return w;
  }
  void save(Writer w) const {
    w.set("p_w_m", p_w_m);
    w.set("hold_s", hold);
  }
  bool operator==(const Waypoint&) const = default;
};

struct Options {
  double mass_kg = 2.9;
  double tiny = 1e-300;
  double third = 1.0 / 3.0;
  double not_a_number = NAN;
  double neg_inf = -INFINITY;
  float ratio = 0.1f;
  std::int64_t big = std::numeric_limits<std::int64_t>::max();
  int negative = -42;
  bool armed = true;
  std::string name = "quote \" backslash \\ newline \n tab \t: # not a comment";
  std::string looks_like_number = "1.5";
  std::string empty;
  Wind wind = Wind::kGusty;
  nanoseconds period{20'000'001};
  nanoseconds negative_delay{-1'500'000'000};
  std::vector<double> samples = {0.1, -2.0, 3e8};
  std::vector<std::string> tags = {"a", "b c", "true"};
  std::vector<int> none;
  Eigen::Matrix3d R = (Eigen::Matrix3d() << 1, 0, 0, 0, 0, -1, 0, 1, 0).finished();
  std::vector<Waypoint> waypoints = {{Eigen::Vector3d(1, 2, 3), milliseconds(500)},
                                     {Eigen::Vector3d(-1, 0.5, 2), milliseconds(0)}};
  double inner_tau_s = 0.15;

  static Options load(Reader r) {
    Options o;
    o.mass_kg = r.required<double>("mass_kg", Range{0.1, 20});
    o.tiny = r.required<double>("tiny");
    o.third = r.required<double>("third");
    o.not_a_number = r.required<double>("not_a_number");
    o.neg_inf = r.required<double>("neg_inf");
    o.ratio = r.required<float>("ratio");
    o.big = r.required<std::int64_t>("big");
    o.negative = r.required<int>("negative");
    o.armed = r.required<bool>("armed");
    o.name = r.required<std::string>("name");
    o.looks_like_number = r.required<std::string>("looks_like_number");
    o.empty = r.required<std::string>("empty");
    o.wind = r.required_enum("wind", kWindNames);
    o.period = r.required<nanoseconds>("period_s");
    o.negative_delay = r.required<nanoseconds>("negative_delay_s");
    o.samples = r.required<std::vector<double>>("samples");
    o.tags = r.required<std::vector<std::string>>("tags");
    o.none = r.required<std::vector<int>>("none");
    o.R = r.required<Eigen::Matrix3d>("R");
    o.waypoints.clear();
    for (Reader w : r.child_list("waypoints")) o.waypoints.push_back(Waypoint::load(w));
    o.inner_tau_s = r.child("inner").required<double>("tau_s");
    r.optional_child("empty_child");
    return o;
  }
  void save(Writer w) const {
    w.set("mass_kg", mass_kg);
    w.set("tiny", tiny);
    w.set("third", third);
    w.set("not_a_number", not_a_number);
    w.set("neg_inf", neg_inf);
    w.set("ratio", ratio);
    w.set("big", big);
    w.set("negative", negative);
    w.set("armed", armed);
    w.set("name", name);
    w.set("looks_like_number", looks_like_number);
    w.set("empty", empty);
    w.set_enum("wind", wind, kWindNames);
    w.set("period_s", period);
    w.set("negative_delay_s", negative_delay);
    w.set("samples", samples);
    w.set("tags", tags);
    w.set("none", none);
    w.set("R", R);
    for (const Waypoint& wp : waypoints) wp.save(w.append("waypoints"));
    w.child("inner").set("tau_s", inner_tau_s);
    w.child("empty_child");
  }
};

TEST(ConfigWriter, RoundTripEmitLoad) {
  const Options a;
  const std::string yaml = to_yaml(a);
  Reader r = reader_of(yaml, "effective.yaml");
  Options b;
  ASSERT_NO_THROW(b = Options::load(r)) << yaml;
  EXPECT_NO_THROW(r.finish());
  EXPECT_EQ(b.mass_kg, a.mass_kg);
  EXPECT_EQ(b.tiny, a.tiny);
  EXPECT_EQ(b.third, a.third);  // bit-exact: shortest representation
  EXPECT_TRUE(std::isnan(b.not_a_number));
  EXPECT_EQ(b.neg_inf, a.neg_inf);
  EXPECT_EQ(b.ratio, a.ratio);
  EXPECT_EQ(b.big, a.big);
  EXPECT_EQ(b.negative, a.negative);
  EXPECT_EQ(b.armed, a.armed);
  EXPECT_EQ(b.name, a.name);
  EXPECT_EQ(b.looks_like_number, a.looks_like_number);
  EXPECT_EQ(b.empty, a.empty);
  EXPECT_EQ(b.wind, a.wind);
  EXPECT_EQ(b.period, a.period);  // exact decimal seconds
  EXPECT_EQ(b.negative_delay, a.negative_delay);
  EXPECT_EQ(b.samples, a.samples);
  EXPECT_EQ(b.tags, a.tags);
  EXPECT_EQ(b.none, a.none);
  EXPECT_EQ(b.R, a.R);
  EXPECT_EQ(b.waypoints, a.waypoints);
  EXPECT_EQ(b.inner_tau_s, a.inner_tau_s);
  // Emitting the loaded options gives the same text.
  EXPECT_EQ(to_yaml(b), yaml);
}

TEST(ConfigWriter, ExactText) {
  Writer w;
  w.set("mass_kg", 2.0);
  w.set("name", "m100");
  w.set("period_s", milliseconds(20));
  w.set("g", Eigen::Vector3d(0, 0, -9.81));
  w.set("I", Eigen::Matrix2d::Identity().eval());
  Writer inner = w.child("inner_loop");
  inner.set("k", 3);
  w.append("wps").set("x_m", 1.5).set("y_m", -1.0);
  w.append("wps");
  w.child("empty");
  w.set("mass_kg", 2.5);  // replaces, keeps the position
  EXPECT_EQ(w.str(),
            "mass_kg: 2.5\n"
            "name: \"m100\"\n"
            "period_s: 0.02\n"
            "g: [0.0, 0.0, -9.81]\n"
            "I: [[1.0, 0.0], [0.0, 1.0]]\n"
            "inner_loop:\n"
            "  k: 3\n"
            "wps:\n"
            "  - x_m: 1.5\n"
            "    y_m: -1.0\n"
            "  - {}\n"
            "empty: {}\n");
  EXPECT_EQ(Writer().str(), "{}\n");
  EXPECT_THROW(Writer().set_enum("wind", static_cast<Wind>(7), kWindNames), std::logic_error);
}

TEST(ConfigWriter, SecondsFormatting) {
  EXPECT_EQ(detail::format_seconds(20'000'000, 1, 1'000'000'000), "0.02");
  EXPECT_EQ(detail::format_seconds(-1'500'000'000, 1, 1'000'000'000), "-1.5");
  EXPECT_EQ(detail::format_seconds(3, 1, 1), "3.0");
  EXPECT_EQ(detail::format_seconds(1, 1, 1'000'000'000), "0.000000001");
  EXPECT_EQ(detail::format_seconds(2, 60, 1), "120.0");  // minutes
}

}  // namespace
}  // namespace kestrel::config
