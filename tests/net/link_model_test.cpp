// LinkModel and LinkRelay: the lossy link the tests and `bench net` put
// between a sender and a receiver; its statistics at a fixed seed, its spec's
// refusals, and the relay's delivery order.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>

#include "net/link_model.h"
#include "net/link_relay.h"
#include "test_errors.h"

namespace microsnap::net {
namespace {

struct Measured {
  double loss = 0, meanBurst = 0, duplicated = 0, reordered = 0;
};

Measured measure(const LinkSpec& spec, int n) {
  LinkModel m(spec);
  for (int i = 0; i < n; ++i) (void)m.next();
  const LinkModel::Counts& c = m.counts();
  Measured r;
  r.loss = static_cast<double>(c.lost) / n;
  r.meanBurst = c.bursts ? static_cast<double>(c.lost) / static_cast<double>(c.bursts) : 0;
  r.duplicated = static_cast<double>(c.duplicated) / n;
  r.reordered = static_cast<double>(c.reordered) / n;
  return r;
}

TEST(LinkModel, IndependentLossIsTheRateAsked) {
  const Measured m = measure(LinkSpec::parse("loss=5%,seed=11"), 200'000);
  EXPECT_NEAR(m.loss, 0.05, 0.002);
  EXPECT_NEAR(m.meanBurst, 1 / (1 - 0.05), 0.02) << "runs of independent losses";
}

TEST(LinkModel, BurstyLossKeepsTheRateAndTheMeanBurst) {
  for (const double burst : {2.0, 5.0, 20.0}) {
    LinkSpec spec = LinkSpec::parse("loss=2%,seed=5");
    spec.burst = burst;
    const Measured m = measure(spec, 400'000);
    EXPECT_NEAR(m.loss, 0.02, 0.003) << "burst " << burst;
    EXPECT_NEAR(m.meanBurst, burst, 0.1 * burst) << "burst " << burst;
  }
}

TEST(LinkModel, DuplicatesReordersAndDelaysAsAsked) {
  LinkModel m(LinkSpec::parse("delay=20ms,jitter=4ms,dup=3%,reorder=2%,reorder-delay=7ms,seed=2"));
  double minDelay = 1e9, maxDelay = 0;
  for (int i = 0; i < 100'000; ++i) {
    for (const double d : m.next()) {
      minDelay = std::min(minDelay, d);
      maxDelay = std::max(maxDelay, d);
    }
  }
  EXPECT_GE(minDelay, 20.0);
  EXPECT_LT(maxDelay, 20.0 + 4.0 + 7.0);
  EXPECT_NEAR(static_cast<double>(m.counts().duplicated) / 1e5, 0.03, 0.003);
  EXPECT_NEAR(static_cast<double>(m.counts().reordered) / 1e5, 0.02, 0.003);
  EXPECT_EQ(m.counts().lost, 0u);
}

TEST(LinkModel, TheSameSeedGivesTheSameFates) {
  const LinkSpec spec = LinkSpec::parse("loss=10%,burst=4,jitter=3ms,dup=5%,seed=9");
  LinkModel a(spec), b(spec);
  for (int i = 0; i < 10'000; ++i) ASSERT_EQ(a.next(), b.next()) << "datagram " << i;
  LinkSpec other = spec;
  other.seed = 10;
  LinkModel c(spec), d(other);
  int differ = 0;
  for (int i = 0; i < 1000; ++i) differ += c.next() != d.next();
  EXPECT_GT(differ, 100);
}

TEST(LinkSpec, ParsesEveryKeyAndSaysItBack) {
  const LinkSpec s = LinkSpec::parse(
      "loss=0.05,burst=5,delay=20ms,jitter=5,dup=1%,reorder=2%,reorder-delay=3ms,seed=42");
  EXPECT_DOUBLE_EQ(s.loss, 0.05);
  EXPECT_DOUBLE_EQ(s.burst, 5);
  EXPECT_DOUBLE_EQ(s.delay_ms, 20);
  EXPECT_DOUBLE_EQ(s.jitter_ms, 5);
  EXPECT_DOUBLE_EQ(s.duplicate, 0.01);
  EXPECT_DOUBLE_EQ(s.reorder, 0.02);
  EXPECT_DOUBLE_EQ(s.reorderDelay_ms, 3);
  EXPECT_EQ(s.seed, 42u);
  const LinkSpec again = LinkSpec::parse(s.toString());
  EXPECT_DOUBLE_EQ(again.loss, s.loss);
  EXPECT_DOUBLE_EQ(again.burst, s.burst);
  EXPECT_EQ(again.seed, s.seed);
  EXPECT_DOUBLE_EQ(LinkSpec::parse("none").loss, 0);
}

TEST(LinkSpec, RefusesWhatNoLinkIsNamingIt) {
  const std::pair<std::string, std::string> cases[] = {
      {"", "empty"},
      {"loss=nan", "loss expects a finite number"},
      {"loss=inf%", "loss expects a finite number"},
      {"loss=1e999", "loss expects a finite number"},
      {"loss=-1%", "loss must be in 0..90%"},
      {"loss=95%", "loss must be in 0..90%"},
      {"burst=0.5", "burst must be in 1..1000"},
      {"burst=1e9", "burst must be in 1..1000"},
      {"delay=1e9ms", "delay must be in 0..10000 ms"},
      {"jitter=-1", "jitter must be in 0..10000 ms"},
      {"dup=101%", "dup must be in 0..100%"},
      {"seed=-1", "seed expects a whole number"},
      {"seed=99999999999", "seed expects a whole number"},
      {"los=5%", "unknown key 'los'"},
      {"loss", "'loss' is not KEY=VALUE"},
      {"loss=1%,loss=2%", "loss is given twice"},
      {"loss=1%,", "a trailing comma"},
      {"loss=80%,burst=1.1", "cannot come in bursts as short as 1.1"},
      {std::string(300, 'x'), "longer than 256 bytes"},
  };
  for (const auto& c : cases) {
    const std::string& text = c.first;
    const std::string& why = c.second;
    const std::string said =
        test::messageOf<std::invalid_argument>([&] { (void)LinkSpec::parse(text); });
    EXPECT_NE(said.find(why), std::string::npos) << "'" << text << "': " << said;
    EXPECT_EQ(said.rfind("link spec: ", 0), 0u) << said;
  }
  LinkSpec hostile;
  hostile.loss = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(LinkModel{hostile}, std::invalid_argument);
}

LinkRelay::Bytes numbered(std::uint32_t i) {
  return {static_cast<std::uint8_t>(i), static_cast<std::uint8_t>(i >> 8)};
}

std::uint32_t numberOf(const LinkRelay::Bytes& b) {
  return static_cast<std::uint32_t>(b[0]) | static_cast<std::uint32_t>(b[1]) << 8;
}

TEST(LinkRelay, WithoutDelaysDeliversAtOnceWhatTheModelKeeps) {
  std::vector<std::uint32_t> got;
  const LinkSpec spec = LinkSpec::parse("loss=10%,dup=5%,seed=3");
  LinkRelay relay(spec, [&](const LinkRelay::Bytes& b) { got.push_back(numberOf(b)); });
  for (std::uint32_t i = 0; i < 2000; ++i) relay.send(numbered(i));
  // The same fates, from the model alone.
  LinkModel model(spec);
  std::vector<std::uint32_t> expected;
  for (std::uint32_t i = 0; i < 2000; ++i) {
    for (std::size_t k = model.next().size(); k > 0; --k) expected.push_back(i);
  }
  EXPECT_EQ(got, expected);
  EXPECT_EQ(relay.counts().lost, model.counts().lost);
  EXPECT_EQ(relay.bytesDelivered(), 2 * expected.size());
}

// With delays the relay's thread delivers in the order of the due times; a
// slow machine makes deliveries late, never out of that order.
TEST(LinkRelay, DelayedDatagramsGoInTheOrderOfTheirDueTimes) {
  std::mutex m;
  std::vector<std::uint32_t> got;
  const LinkSpec spec = LinkSpec::parse("loss=5%,delay=2ms,reorder=10%,reorder-delay=3ms,seed=8");
  {
    LinkRelay relay(spec, [&](const LinkRelay::Bytes& b) {
      std::lock_guard lock(m);
      got.push_back(numberOf(b));
    });
    for (std::uint32_t i = 0; i < 500; ++i) relay.send(numbered(i));
    relay.flush();
    EXPECT_EQ(got.size(), 500 - relay.counts().lost);
  }
  // Every datagram the model kept arrived once; the unreordered ones in order.
  LinkModel model(spec);
  std::vector<std::uint32_t> kept, inOrder;
  for (std::uint32_t i = 0; i < 500; ++i) {
    const std::vector<double> d = model.next();
    if (d.empty()) continue;
    kept.push_back(i);
    if (d[0] < 2.5) inOrder.push_back(i);
  }
  std::vector<std::uint32_t> sorted = got;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(sorted, kept);
  std::vector<std::uint32_t> gotInOrder;
  for (const std::uint32_t i : got) {
    if (std::find(inOrder.begin(), inOrder.end(), i) != inOrder.end()) gotInOrder.push_back(i);
  }
  EXPECT_EQ(gotInOrder, inOrder) << "datagrams of the same delay keep the order they were sent in";
}

}  // namespace
}  // namespace microsnap::net
