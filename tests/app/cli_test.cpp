// Command-line options reject what they do not understand, naming it.
#include "app/cli/cli.h"

#include <gtest/gtest.h>

#include "app/cli/link_options.h"

#include "test_errors.h"

namespace microsnap::app {
namespace {

std::string usageError(const std::vector<std::string>& args) {
  return test::messageOf<UsageError>([&] {
    const Options o("cmd", args, {"views", "step"}, {"fast"});
    (void)o.integer("views", 1, 1, 100);
    (void)o.real("step", 1.0, -10.0, 10.0);
  });
}

TEST(Options, ABearingIsTwoDegreesInRangeAndAnythingElseIsNamed) {
  const Options given("cmd", {"--target", "-12.5,5"}, {"target"});
  EXPECT_EQ(given.bearing("target"), std::make_pair(-12.5, 5.0));
  EXPECT_EQ(Options("cmd", {}, {"target"}).bearing("target"), std::nullopt);
  for (const std::string& bad :
       std::vector<std::string>{"nan,0", "0,nan", "inf,0", "1e999,0", "361,0", "0,-90.5", "1,2,3",
                                "10", "", "a,b", "1;2", std::string(10000, '1') + ",0"}) {
    const std::string why = test::messageOf<UsageError>([&] {
      (void)Options("cmd", {"--click-bearing", bad}, {"click-bearing"}).bearing("click-bearing");
    });
    EXPECT_NE(why.find("--click-bearing expects AZ,EL in degrees"), std::string::npos) << bad;
    EXPECT_LT(why.size(), 200u) << "a huge value is not echoed whole";
  }
}

TEST(LinkOptions, FecIsAutoOffOrAPercentAndAnythingElseIsNamed) {
  auto fec = [](const std::string& v) {
    return fecOption(Options("cmd", {"--fec", v}, {"fec"}), "cmd");
  };
  EXPECT_EQ(fecOption(Options("cmd", {}, {"fec"}), "cmd").fec, net::RateControl::Fec::Adaptive);
  EXPECT_EQ(fec("off").fec, net::RateControl::Fec::Off);
  EXPECT_EQ(fec("25%").fec, net::RateControl::Fec::Fixed);
  EXPECT_DOUBLE_EQ(fec("25%").fixedParity, 0.25);
  EXPECT_DOUBLE_EQ(fec("100%").fixedParity, 1.0);
  EXPECT_EQ(fecText(fec("7%")), "7%");
  for (const std::string& bad :
       std::vector<std::string>{"0%", "101%", "-5%", "25", "%", "25%%", "2.5%", "nan%", "1e2%",
                                "99999999999%", "", "AUTO", std::string(10000, '9') + "%"}) {
    const std::string why = test::messageOf<UsageError>([&] { (void)fec(bad); });
    EXPECT_NE(why.find("cmd: --fec expects auto, off or a share"), std::string::npos) << bad;
    EXPECT_LT(why.size(), 200u) << "a huge value is not echoed whole";
  }
}

TEST(Options, ParsesValuesAndFlags) {
  const Options o("cmd", {"--views", "12", "--fast", "--step", "-2.5"}, {"views", "step"},
                  {"fast"});
  EXPECT_EQ(o.integer("views", 1, 1, 100), 12);
  EXPECT_DOUBLE_EQ(o.real("step", 1.0, -10.0, 10.0), -2.5);
  EXPECT_TRUE(o.flag("fast"));
  EXPECT_EQ(o.text("missing", "x"), "x");
}

TEST(Options, TakesNameEqualsValueAndNegativeNumbers) {
  const Options o("cmd", {"--views=12", "--step", "-2.5", "--target=-30,-5"},
                  {"views", "step", "target"});
  EXPECT_EQ(o.integer("views", 1, 1, 100), 12);
  EXPECT_DOUBLE_EQ(o.real("step", 1.0, -10.0, 10.0), -2.5);
  EXPECT_EQ(o.bearing("target"), std::make_pair(-30.0, -5.0));
}

TEST(Options, NamesAnOptionGivenTwiceOrOddlyWritten) {
  EXPECT_EQ(usageError({"--views", "2", "--views", "3"}), "cmd: --views is given more than once");
  EXPECT_EQ(usageError({"--fast", "--fast"}), "cmd: --fast is given more than once");
  EXPECT_EQ(usageError({"--colour=red"}), "cmd: unknown option '--colour'");
  EXPECT_EQ(usageError({"-v", "2"}), "cmd: unexpected argument '-v'");
  EXPECT_EQ(usageError({"--"}), "cmd: unexpected argument '--'");
  EXPECT_EQ(usageError({"--views", "--fast"}), "cmd: --views needs a value");
  EXPECT_EQ(usageError({"--fast=yes"}), "cmd: --fast takes no value");
}

TEST(Options, NamesWhatIsWrong) {
  EXPECT_EQ(usageError({"--colour", "red"}), "cmd: unknown option '--colour'");
  EXPECT_EQ(usageError({"stray"}), "cmd: unexpected argument 'stray'");
  EXPECT_EQ(usageError({"--views"}), "cmd: --views needs a value");
  EXPECT_EQ(usageError({"--views", "12x"}),
            "cmd: --views expects a whole number in 1..100, got '12x'");
  EXPECT_EQ(usageError({"--views", "0"}), "cmd: --views expects a whole number in 1..100, got '0'");
  EXPECT_EQ(usageError({"--step", "nan"}), "cmd: --step expects a number in [-10, 10], got 'nan'");
  EXPECT_EQ(usageError({"--step", "11"}), "cmd: --step expects a number in [-10, 10], got '11'");
  EXPECT_EQ(usageError({"--views", "7", "--step", "3"}), "");
}

}  // namespace
}  // namespace microsnap::app
