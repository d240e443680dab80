// The parameter tables: every row's default lies in its range, set() takes
// the range's edges and refuses what lies beyond or is not a number, and the
// Settings panel, the help and docs/HEADLESS.md list exactly the tables' rows.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

#include "app/cli/cli.h"
#include "app/cli/commands.h"
#include "app/cli/stream_options.h"
#include "app/cli/usage.h"
#include "app/pipeline/pipeline.h"
#include "app/simulation/experiment.h"
#include "app/simulation/script.h"
#include "app/window_session/snapshot_builder.h"
#include "test_errors.h"

namespace microsnap::app {
namespace {

using graph::ParamInfo;
using graph::ParamType;

// Every row PipelineParams::set() takes, with its value in `p`: the
// pipeline's, then the stage's (reached through PipelineParams::stage).
struct AnyRow {
  ParamInfo info;
  double value;
};
std::vector<AnyRow> everyRow(const PipelineParams& p = {}) {
  std::vector<AnyRow> rows;
  for (const auto& r : pipelineParamTable()) rows.push_back({r.info, r.get(p)});
  for (const auto& r : graph::stageParamTable()) rows.push_back({r.info, r.get(p.stage)});
  return rows;
}

std::string text(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

std::string refusalOf(PipelineParams& p, const std::string& name, const std::string& value) {
  return test::messageOf<std::invalid_argument>([&] { p.set(name, value); });
}

TEST(ParamTable, EveryDefaultLiesInItsRange) {
  std::set<std::string> names;
  for (const AnyRow& r : everyRow()) {
    const ParamInfo& i = r.info;
    SCOPED_TRACE(std::string(i.name));
    EXPECT_TRUE(names.insert(std::string(i.name)).second) << "two rows of one name";
    EXPECT_FALSE(i.description.empty());
    EXPECT_LE(i.min, i.max);
    EXPECT_GE(r.value, i.min);
    EXPECT_LE(r.value, i.max);
    if (i.type != ParamType::Real) {
      EXPECT_EQ(r.value, std::floor(r.value));
    }
    if (i.type == ParamType::Choice) {
      EXPECT_EQ(i.min, 0);
      EXPECT_EQ(i.max + 1, static_cast<double>(i.choices.size()));
      EXPECT_FALSE(i.inSettings()) << "the Settings panel offers numbers only";
    }
    if (i.inSettings()) {
      EXPECT_GE(i.sliderMin, i.min);
      EXPECT_LE(i.sliderMax, i.max);
    }
  }
}

// The configuration the thesis's experiments and our speed targets were
// measured with: the bundled scripts' graph digests depend on it.
TEST(ParamTable, PipelineDefaultsAreTheMeasuredConfiguration) {
  const PipelineParams p;
  EXPECT_EQ(p.usurf.hessianThreshold, 1000.0);
  EXPECT_EQ(p.usurf.nOctaves, 3);
  EXPECT_EQ(p.usurf.nOctaveLayers, 2);
  EXPECT_EQ(p.usurf.maxKeypoints, 300);
  EXPECT_EQ(p.usurf.initSampleStep, 1);
  EXPECT_FALSE(p.usurf.extended);
  EXPECT_EQ(p.routeAlgorithm, graph::RouteAlgorithm::Dijkstra);
  EXPECT_EQ(p.stage.persistenceFrames, 3);
  EXPECT_EQ(p.stage.seed, 1U);
}

TEST(ParamTable, SetAcceptsTheRangeAndItsEdges) {
  const std::vector<AnyRow> rows = everyRow();
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const ParamInfo& i = rows[k].info;
    SCOPED_TRACE(std::string(i.name));
    if (i.type == ParamType::Choice) {
      for (const std::string_view choice : i.choices) {
        PipelineParams p;
        p.set(std::string(i.name), std::string(choice));
        EXPECT_EQ(graph::formatParam(i, everyRow(p)[k].value), choice);
      }
      continue;
    }
    for (const double v : {i.min, i.max, rows[k].value}) {
      PipelineParams p;
      EXPECT_EQ(refusalOf(p, std::string(i.name), text(v)), "") << text(v);
      EXPECT_EQ(everyRow(p)[k].value, v);
      PipelineParams q;  // as help and toString() print it
      EXPECT_EQ(refusalOf(q, std::string(i.name), graph::formatParam(i, v)), "");
      EXPECT_EQ(everyRow(q)[k].value, v);
    }
  }
}

TEST(ParamTable, SetRefusesWhatIsNotAValueOfTheRow) {
  const std::string huge(10000, '1');
  const std::string longZero = std::string(9999, '0') + "1";  // 1, were it not so long
  const std::vector<AnyRow> rows = everyRow();
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const ParamInfo& i = rows[k].info;
    SCOPED_TRACE(std::string(i.name));
    std::vector<std::string> bad = {"",      "1x",  "nan", "NaN",      "inf", "-inf",
                                    "1e999", " 1",  "1 ",  "0x10",     huge,  longZero,
                                    "+1",    "1,5", "one", "dijkstra!"};
    if (i.type == ParamType::Choice) {
      bad.push_back("0");
      bad.push_back(std::string(i.choices[0]) + " ");
    } else {
      const double eps = i.type == ParamType::Integer ? 1.0 : 1e-6 * std::max(1.0, i.max);
      bad.push_back(text(i.min - eps));
      bad.push_back(text(i.max + eps));
      if (i.type == ParamType::Integer) bad.push_back(text(i.min + 0.5));
    }
    for (const std::string& value : bad) {
      PipelineParams p;
      const std::string before = p.stage.toString();
      const std::string why = refusalOf(p, std::string(i.name), value);
      EXPECT_EQ(why.rfind("parameter " + std::string(i.name) + ": '", 0), 0U)
          << "'" << value.substr(0, 40) << "': " << why;
      EXPECT_NE(why.find(graph::valuesOf(i)), std::string::npos) << why;
      EXPECT_LT(why.size(), 200U) << "the value is echoed cut";
      EXPECT_EQ(p.stage.toString(), before);
      EXPECT_EQ(everyRow(p)[k].value, rows[k].value);
    }
  }
}

TEST(ParamTable, OneErrorTextNamesTheParameterItsValuesAndUnit) {
  PipelineParams p;
  EXPECT_EQ(refusalOf(p, "persistenceFrames", "0"),
            "parameter persistenceFrames: '0' is not a whole number in [1, 100] frames");
  EXPECT_EQ(refusalOf(p, "persistenceGate_px", "1x"),
            "parameter persistenceGate_px: '1x' is not a number in [1, 1000] px");
  EXPECT_EQ(refusalOf(p, "hessianThreshold", "nan"),
            "parameter hessianThreshold: 'nan' is not a number in [0, 1000000000]");
  EXPECT_EQ(refusalOf(p, "rawFeatures", "300.5"),
            "parameter rawFeatures: '300.5' is not a whole number in [1, 100000] features");
  EXPECT_EQ(refusalOf(p, "routeAlgorithm", "bfs"),
            "parameter routeAlgorithm: 'bfs' is not one of dijkstra, astar, bidirectional");
  EXPECT_EQ(refusalOf(p, "matchRatio", std::string(10000, '1')),
            "parameter matchRatio: '" + std::string(32, '1') +
                "...' (10000 characters) is not a number in [0, 1]");
  EXPECT_EQ(refusalOf(p, "matchRatio", "0.5\n\x1b[2J"),
            "parameter matchRatio: '0.5??[2J' is not a number in [0, 1]");
  EXPECT_EQ(refusalOf(p, "noSuchParameter", "1"), "unknown parameter 'noSuchParameter'");
  EXPECT_EQ(refusalOf(p, std::string(100, 'x'), "1"),
            "unknown parameter '" + std::string(32, 'x') + "...' (100 characters)");
  graph::MicrosnapshotParams stage;
  EXPECT_EQ(test::messageOf<std::invalid_argument>([&] { stage.set("gapBridge_s", "61"); }),
            "parameter gapBridge_s: '61' is not a number in [0, 60] s");
  EXPECT_EQ(test::messageOf<std::invalid_argument>([&] { stage.set("rawFeatures", "1"); }),
            "unknown parameter 'rawFeatures'");
}

TEST(ParamTable, ScriptsAndTheCommandLineNameWhereTheValueWas) {
  const HeadlessScript s = parseScript(
      "panorama p.jpg\nhold 1\nparam persistenceFrames 3\nparam persistenceFrames 101\n",
      "scripts/test.msnap");
  EXPECT_EQ(test::messageOf<ScriptError>([&] { (void)pipelineParamsOf(s); }),
            "scripts/test.msnap:4: parameter persistenceFrames: '101' is not a whole number in "
            "[1, 100] frames");
  const auto cliError = [](const std::string& list) {
    return test::messageOf<UsageError>([&] {
      (void)streamParamsFrom(Options("microsnap replay", {"--param", list}, kStreamOptions));
    });
  };
  EXPECT_EQ(cliError("matchRatio=0.7,routeAlgorithm=astar"), "");
  EXPECT_EQ(cliError("matchRatio=0.7,wideEvery=0"),
            "--param: parameter wideEvery: '0' is not a whole number in [1, 1000000] frames");
  EXPECT_EQ(cliError("colour=red"), "--param: unknown parameter 'colour'");
}

TEST(ParamTable, ToStringListsEveryStageRow) {
  graph::MicrosnapshotParams p;
  p.set("matchRatio", "0.75");
  const std::string s = p.toString();
  for (const auto& r : graph::stageParamTable()) {
    EXPECT_NE(s.find(std::string(r.info.name) + "="), std::string::npos) << r.info.name;
  }
  EXPECT_NE(s.find("matchRatio=0.75 "), std::string::npos) << s;
}

TEST(ParamTable, SettingsPanelShowsTableRowsWithTheirBounds) {
  graph::MicrosnapshotParams now;
  now.set("closureSlack_deg", "360");  // beyond the slider, as a script may set it
  now.set("persistenceFrames", "5");
  const std::vector<ui::Setting> settings = settingsOf(now);
  std::set<std::string> shown;
  for (const ui::Setting& s : settings) {
    SCOPED_TRACE(s.name);
    shown.insert(s.name);
    const auto* row = graph::findParam(graph::stageParamTable(), s.name);
    ASSERT_NE(row, nullptr) << "not a row of the stage's table";
    const ParamInfo& i = row->info;
    EXPECT_TRUE(i.inSettings());
    EXPECT_EQ(s.min, i.min);
    EXPECT_EQ(s.max, i.max);
    EXPECT_EQ(s.sliderMin, i.sliderMin);
    EXPECT_EQ(s.sliderMax, i.sliderMax);
    EXPECT_EQ(s.integer, i.type == ParamType::Integer);
    EXPECT_EQ(s.help, i.description);
    EXPECT_EQ(s.values, graph::valuesOf(i));
    EXPECT_EQ(s.value, row->get(now));
    EXPECT_EQ(s.defaultValue, row->get(graph::MicrosnapshotParams{}));
    // What the panel posts at its edges and for its reset, the stage takes.
    graph::MicrosnapshotParams p;
    char t[32];
    for (const double v : {s.sliderMin, s.sliderMax, s.defaultValue}) {
      std::snprintf(t, sizeof t, "%.9g", v);
      EXPECT_NO_THROW(p.set(s.name, t)) << t;
    }
  }
  for (const auto& r : graph::stageParamTable()) {
    EXPECT_EQ(shown.contains(std::string(r.info.name)), r.info.inSettings()) << r.info.name;
  }
  EXPECT_EQ(settings.size(), 20U);  // all but wideSlice and seed
}

// The detector commands' U-SURF options say the pipeline's values and the
// ranges UsurfParams holds them to, not numbers of their own.
TEST(ParamTable, HelpGivesTheUsurfOptionsThePipelinesDefaults) {
  using U = features::UsurfParams;
  const U d = PipelineParams{}.usurf;
  const std::string help = usage(false);
  std::ostringstream threshold;
  threshold << "hessianThreshold (" << d.hessianThreshold << ")";
  EXPECT_NE(help.find(threshold.str()), std::string::npos) << help;
  EXPECT_NE(help.find("nOctaves, 1.." + std::to_string(U::kMaxOctaves) + " (" +
                      std::to_string(d.nOctaves) + ")"),
            std::string::npos);
  EXPECT_NE(help.find("nOctaveLayers, 1.." + std::to_string(U::kMaxOctaveLayers) + " (" +
                      std::to_string(d.nOctaveLayers) + ": filter sizes 9, 15"),
            std::string::npos);
  EXPECT_NE(help.find("first octave, 1.." + std::to_string(U::kMaxSampleStep) + " (" +
                      std::to_string(d.initSampleStep) + ")"),
            std::string::npos);
  const std::string tooMany = test::messageOf<UsageError>([&] {
    (void)usurfParamsFrom(
        Options("cmd", {"--octaves", std::to_string(U::kMaxOctaves + 1)}, kUsurfOptions));
  });
  EXPECT_NE(
      tooMany.find("--octaves expects a whole number in 1.." + std::to_string(U::kMaxOctaves)),
      std::string::npos)
      << tooMany;
}

TEST(ParamTable, HelpListsEveryRow) {
  const std::string help = usage(true);
  const std::string params = parametersHelp();
  const std::string brief = usage(false);
  EXPECT_NE(help.find(params), std::string::npos);
  EXPECT_NE(brief.find("help [params]"), std::string::npos);
  EXPECT_NE(help.find("--param N=V"), std::string::npos);
  for (const AnyRow& r : everyRow()) {
    SCOPED_TRACE(std::string(r.info.name));
    const std::string lines = graph::describeParam(r.info, r.value);
    EXPECT_NE(params.find(lines), std::string::npos) << lines;
    EXPECT_NE(lines.find(graph::valuesOf(r.info)), std::string::npos);
    std::string byDefault = "(";
    byDefault.append(graph::formatParam(r.info, r.value)).append(")");
    EXPECT_NE(lines.find(byDefault), std::string::npos);
    EXPECT_EQ(brief.find(lines), std::string::npos) << "a mistake prints the short usage";
  }
  EXPECT_NE(params.find("  persistenceGate_px    a number in [1, 1000] px (8), Settings slider "
                        "[1, 50]\n"),
            std::string::npos)
      << params;
  EXPECT_NE(params.find("  seed                  a whole number in [0, 9007199254740991] (1)\n"),
            std::string::npos)
      << params;
}

// docs/HEADLESS.md holds `microsnap help params` verbatim (regenerate it with
// that command when a row changes).
TEST(ParamTable, HeadlessDocListsTheTable) {
  std::ifstream in(std::string(MICROSNAP_TEST_DOCS) + "/HEADLESS.md");
  ASSERT_TRUE(in) << MICROSNAP_TEST_DOCS;
  std::stringstream doc;
  doc << in.rdbuf();
  const std::string text = doc.str();
  const std::string mark = "<!-- microsnap help params -->\n```\n";
  const std::size_t begin = text.find(mark);
  ASSERT_NE(begin, std::string::npos) << "HEADLESS.md lacks " << mark;
  const std::size_t end = text.find("```\n", begin + mark.size());
  ASSERT_NE(end, std::string::npos);
  EXPECT_EQ(text.substr(begin + mark.size(), end - begin - mark.size()), parametersHelp());
}

}  // namespace
}  // namespace microsnap::app
