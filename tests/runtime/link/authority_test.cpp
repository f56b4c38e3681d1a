// Command authority's state machine (runtime/link/authority.h) on its own, without sockets:
// every transition of the table, the refusals and the events that change nothing included.
#include "link/authority.h"

#include <gtest/gtest.h>

#include <set>

namespace fl = fms::link;
using Kind = fl::AuthorityEvent::Kind;
using S = fl::AuthorityState;
using T = fl::AuthorityTransition;

namespace {

constexpr double kSilence = 3, kLandAfter = 30;
constexpr std::uint32_t kA = 7, kB = 9;

fl::AuthorityEvent ev(Kind kind, std::uint32_t link, double now = 0) {
  return {kind, link, now, 0};
}
fl::AuthorityEvent tick(double now, double commander_last_frame_at = 0) {
  return {Kind::kTick, 0, now, commander_last_frame_at};
}

// A machine in each state: free; held by kA (frame at 0); lost since t = 10 (kA held it).
fl::Authority free_machine() {
  return fl::Authority(kSilence, kLandAfter);
}
fl::Authority held_by_a() {
  fl::Authority m = free_machine();
  m.step(ev(Kind::kTake, kA));
  return m;
}
fl::Authority lost_at_10() {
  fl::Authority m = held_by_a();
  m.step(ev(Kind::kClosed, kA, 10));
  return m;
}

void expect_step(const fl::AuthorityStep& s, T t, S from, S to, std::uint32_t previous) {
  EXPECT_EQ(s.transition, t) << fl::to_string(s.transition) << " instead of " << fl::to_string(t);
  EXPECT_EQ(s.from, from) << fl::to_string(s.from);
  EXPECT_EQ(s.to, to) << fl::to_string(s.to);
  EXPECT_EQ(s.previous, previous);
}

}  // namespace

TEST(LinkAuthority, StartsFreeWithNobodyCommanding) {
  const fl::Authority m = free_machine();
  EXPECT_EQ(m.state(), S::kFree);
  EXPECT_EQ(m.commander(), 0u);
  EXPECT_FALSE(m.commands(kA));
  EXPECT_LT(m.lost_at(), 0);
}

TEST(LinkAuthority, FreeAttachAsCommanderOrTakeIsTook) {
  for (const Kind k : {Kind::kAttachAsCommander, Kind::kTake}) {
    fl::Authority m = free_machine();
    expect_step(m.step(ev(k, kA)), T::kTook, S::kFree, S::kHeld, 0);
    EXPECT_TRUE(m.commands(kA));
    EXPECT_EQ(m.commander(), kA);
  }
}

TEST(LinkAuthority, FreeReleaseOrCloseIsNotTheHolder) {
  for (const Kind k : {Kind::kRelease, Kind::kClosed}) {
    fl::Authority m = free_machine();
    expect_step(m.step(ev(k, kA)), T::kNotHolder, S::kFree, S::kFree, 0);
    EXPECT_EQ(m.state(), S::kFree);
    EXPECT_LT(m.lost_at(), 0);  // no failsafe from a link that did not command
  }
}

TEST(LinkAuthority, FreeTickIsNothingDue) {
  fl::Authority m = free_machine();
  expect_step(m.step(tick(1e6)), T::kNothingDue, S::kFree, S::kFree, 0);
}

TEST(LinkAuthority, HeldAttachAsCommanderByAnotherIsRefused) {
  fl::Authority m = held_by_a();
  expect_step(m.step(ev(Kind::kAttachAsCommander, kB)), T::kAttachRefused, S::kHeld, S::kHeld, kA);
  EXPECT_TRUE(m.commands(kA));
  EXPECT_FALSE(m.commands(kB));
}

TEST(LinkAuthority, HeldAttachOrTakeByTheHolderChangesNothing) {
  for (const Kind k : {Kind::kAttachAsCommander, Kind::kTake}) {
    fl::Authority m = held_by_a();
    expect_step(m.step(ev(k, kA)), T::kAlreadyHeld, S::kHeld, S::kHeld, kA);
    EXPECT_TRUE(m.commands(kA));
  }
}

// A take is not refused when another link commands: it takes command from it (docs/link.md).
TEST(LinkAuthority, HeldTakeByAnotherIsTookOver) {
  fl::Authority m = held_by_a();
  expect_step(m.step(ev(Kind::kTake, kB)), T::kTookOver, S::kHeld, S::kHeld, kA);
  EXPECT_TRUE(m.commands(kB));
  EXPECT_FALSE(m.commands(kA));
  EXPECT_LT(m.lost_at(), 0);  // a take is not a lost link
}

TEST(LinkAuthority, HeldReleaseByTheHolderIsReleasedWithoutAFailsafe) {
  fl::Authority m = held_by_a();
  expect_step(m.step(ev(Kind::kRelease, kA, 5)), T::kReleased, S::kHeld, S::kFree, kA);
  EXPECT_EQ(m.commander(), 0u);
  EXPECT_LT(m.lost_at(), 0);
  expect_step(m.step(tick(1e6)), T::kNothingDue, S::kFree, S::kFree, 0);  // no landing follows
}

TEST(LinkAuthority, HeldReleaseOrCloseByANonHolderIsRefused) {
  for (const Kind k : {Kind::kRelease, Kind::kClosed}) {
    fl::Authority m = held_by_a();
    expect_step(m.step(ev(k, kB)), T::kNotHolder, S::kHeld, S::kHeld, kA);
    EXPECT_TRUE(m.commands(kA));
  }
}

TEST(LinkAuthority, HeldCloseByTheHolderIsLostAndTheFailsafeBegins) {
  fl::Authority m = held_by_a();
  expect_step(m.step(ev(Kind::kClosed, kA, 12.5)), T::kLostClosed, S::kHeld, S::kLost, kA);
  EXPECT_EQ(m.commander(), 0u);
  EXPECT_EQ(m.lost_at(), 12.5);
}

TEST(LinkAuthority, HeldTickLosesTheCommanderOnlyPastTheSilence) {
  fl::Authority m = held_by_a();
  // Exactly command_silence_s since its last frame is not yet too long.
  expect_step(m.step(tick(10 + kSilence, 10)), T::kNothingDue, S::kHeld, S::kHeld, kA);
  expect_step(m.step(tick(10 + kSilence + 0.01, 10)), T::kLostSilent, S::kHeld, S::kLost, kA);
  EXPECT_EQ(m.lost_at(), 10 + kSilence + 0.01);
}

TEST(LinkAuthority, LostAttachAsCommanderOrTakeCallsTheLandingOff) {
  for (const Kind k : {Kind::kAttachAsCommander, Kind::kTake}) {
    fl::Authority m = lost_at_10();
    expect_step(m.step(ev(k, kB, 11)), T::kCalledOff, S::kLost, S::kHeld, 0);
    EXPECT_TRUE(m.commands(kB));
    EXPECT_LT(m.lost_at(), 0);
    // The landing's time passes with a commander that is not silent: nothing lands.
    expect_step(m.step(tick(10 + kLandAfter, 10 + kLandAfter - 1)), T::kNothingDue, S::kHeld,
                S::kHeld, kB);
  }
}

TEST(LinkAuthority, LostReleaseOrCloseIsNotTheHolderAndKeepsTheFailsafe) {
  for (const Kind k : {Kind::kRelease, Kind::kClosed}) {
    fl::Authority m = lost_at_10();
    expect_step(m.step(ev(k, kA, 15)), T::kNotHolder, S::kLost, S::kLost, 0);
    EXPECT_EQ(m.lost_at(), 10);  // the failsafe's clock is not restarted
  }
}

TEST(LinkAuthority, LostTickLandsOnceTheFailsafesTimeIsUp) {
  fl::Authority m = lost_at_10();
  expect_step(m.step(tick(10 + kLandAfter - 0.01)), T::kNothingDue, S::kLost, S::kLost, 0);
  expect_step(m.step(tick(10 + kLandAfter)), T::kLanded, S::kLost, S::kFree, 0);
  EXPECT_LT(m.lost_at(), 0);
  expect_step(m.step(tick(1e6)), T::kNothingDue, S::kFree, S::kFree, 0);  // lands once
}

// Every event in every state has an outcome, and every transition is reached by one.
TEST(LinkAuthority, EveryEventInEveryStateHasANamedOutcome) {
  std::set<T> reached;
  const Kind kinds[] = {Kind::kAttachAsCommander, Kind::kTake, Kind::kRelease, Kind::kClosed,
                        Kind::kTick};
  for (const auto make : {free_machine, held_by_a, lost_at_10})
    for (const Kind k : kinds)
      for (const std::uint32_t link : {kA, kB})
        for (const double now : {11.0, 1e6}) {
          fl::Authority m = make();
          const fl::AuthorityStep s = m.step({k, k == Kind::kTick ? 0 : link, now, 0});
          EXPECT_STRNE(fl::to_string(s.transition), "?");
          EXPECT_EQ(s.to, m.state());
          reached.insert(s.transition);
        }
  EXPECT_EQ(reached.size(), static_cast<std::size_t>(T::kNothingDue) + 1);
}
