// The CANopen master against six fake CiA 402 drives on the in-process bus: boot to operation
// enabled, 10,000 cycles at 250 Hz with set-points and feedback exact to the count, and every
// bus and drive fault seen within two cycles. The master's liveness and the drives' quirks:
// test_canopen_liveness.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "base/heap.hpp"
#include "support/canopen_rig.hpp"

namespace vgfc::hal {
namespace {

using test::cyclesUntil;
using test::expectedCounts;
using test::kCountsPerRev;
using test::kPeriod;
using test::Rig;
using test::Sniffer;

TEST(CanOpenMaster, BootsSixDrivesToOperationEnabled) {
  Joints q0;
  q0 << 0.1, -0.2, 0.3, -0.4, 0.5, -0.6;
  Rig rig(1.0, q0);
  EXPECT_EQ(rig.master->power(), JointPower::kDisabled);
  const int cycles = rig.enable();
  ASSERT_GT(cycles, 0) << rig.master->detail();
  std::printf("enabled after %d cycles (%.0f ms at 250 Hz)\n", cycles, cycles * 4.0);
  EXPECT_LT(cycles, 60);
  for (int j = 0; j < kJointCount; ++j) {
    FakeCia402Drive& d = rig.drive(j);
    EXPECT_EQ(d.nmt(), canopen::NmtState::kOperational);
    EXPECT_EQ(d.state(), cia402::State::kOperationEnabled);
    EXPECT_EQ(d.mode(), cia402::kModeCyclicSyncPosition);
    EXPECT_TRUE(d.pdoMappingOk());
    EXPECT_EQ(d.abortOption(), 3);
    EXPECT_EQ(rig.master->drive(j).state, cia402::State::kOperationEnabled);
  }
  // The drives did not move while enabling, and the master reports where they are.
  rig.hold();
  for (int j = 0; j < kJointCount; ++j) EXPECT_NEAR(rig.state.q_rad[j], q0[j], 1e-6);
  EXPECT_EQ(rig.state.fresh_mask, 0x3f);
  EXPECT_EQ(rig.master->faults().bits, 0u);
}

TEST(CanOpenMaster, TenThousandCyclesExactToTheCount) {
  Rig rig(1.0);
  ASSERT_GT(rig.enable(), 0);
  const std::uint64_t syncs0 = rig.drive(0).syncs();
  const std::uint64_t cycles0 = rig.master->cycles();
  std::array<std::int32_t, kJointCount> previous{};
  bool have_previous = false;
  for (int k = 0; k < 10000; ++k) {
    const double t = k * 0.004;
    Joints q;
    for (int j = 0; j < kJointCount; ++j) q[j] = 0.3 * std::sin(2 * std::numbers::pi * 0.5 * t + j) + 0.01 * j;
    rig.bus.advance(rig.clock.now());
    rig.master->read(&rig.state);
    // Feedback: what the drives report now is exactly the previous cycle's set-point.
    if (have_previous) {
      for (int j = 0; j < kJointCount; ++j) {
        ASSERT_EQ(rig.master->drive(j).actual_counts, previous[static_cast<std::size_t>(j)]) << "cycle " << k;
        ASSERT_EQ(rig.drive(j).actual(), previous[static_cast<std::size_t>(j)]);
      }
      ASSERT_EQ(rig.state.fresh_mask, 0x3f);
    }
    ASSERT_TRUE(rig.master->command(q));
    const Joints qd = rig.config.convention.toDrive(q);
    for (int j = 0; j < kJointCount; ++j) {
      const std::int32_t want = expectedCounts(qd[j], rig.config.scales[static_cast<std::size_t>(j)]);
      ASSERT_EQ(rig.drive(j).target(), want) << "cycle " << k << " joint " << j;
      previous[static_cast<std::size_t>(j)] = want;
    }
    have_previous = true;
    rig.clock.sleepUntil(rig.clock.now() + kPeriod);
  }
  EXPECT_EQ(rig.drive(0).syncs() - syncs0, 10000u);
  EXPECT_EQ(rig.master->cycles() - cycles0, 10000u);
  EXPECT_EQ(rig.master->faults().bits, 0u) << rig.master->detail();
  EXPECT_EQ(rig.bus.stats().rx_overflows, 0u);
  // The reported angles are the counts converted back, linkage convention undone.
  rig.master->read(&rig.state);
  Joints q_drive;
  for (int j = 0; j < kJointCount; ++j) q_drive[j] = countsToRad(previous[static_cast<std::size_t>(j)], rig.config.scales[static_cast<std::size_t>(j)]);
  const Joints q = rig.config.convention.fromDrive(q_drive);
  for (int j = 0; j < kJointCount; ++j) EXPECT_EQ(rig.state.q_rad[j], q[j]);
}

TEST(CanOpenMaster, CyclesAllocateNothing) {
  Rig rig;
  ASSERT_GT(rig.enable(), 0);
  heap::Probe probe;
  for (int k = 0; k < 1000; ++k) rig.hold();
  EXPECT_EQ(probe.count(), 0u);
}


TEST(CanOpenMaster, EmergencyWithinTwoCycles) {
  Rig rig;
  ASSERT_GT(rig.enable(), 0);
  rig.drive(3).injectEmcy(0x4210, 0x09);  // excess temperature, an error (generic + temperature)
  const int k = cyclesUntil(rig, kJointEmergency);
  EXPECT_GE(k, 1);
  EXPECT_LE(k, 2);
  EXPECT_EQ(rig.master->faults().emcy_code, 0x4210);
  EXPECT_EQ(rig.master->faults().joint_mask, 1u << 3);
  EXPECT_EQ(rig.master->power(), JointPower::kFault);
  EXPECT_NE(std::string(rig.master->detail()).find("joint 4"), std::string::npos) << rig.master->detail();
}

TEST(CanOpenMaster, DriveFaultWithinTwoCycles) {
  Rig rig;
  ASSERT_GT(rig.enable(), 0);
  rig.drive(1).injectFault(0x2310);  // overcurrent
  const int k = cyclesUntil(rig, kJointDriveFault);
  EXPECT_GE(k, 1);
  EXPECT_LE(k, 2);
  EXPECT_TRUE(rig.master->faults().bits & kJointEmergency);
  EXPECT_EQ(rig.master->drive(1).state, cia402::State::kFault);
  // The master does not reset a drive fault by itself.
  for (int i = 0; i < 10; ++i) rig.hold();
  EXPECT_EQ(rig.drive(1).state(), cia402::State::kFault);
}

TEST(CanOpenMaster, LostHeartbeatWithinTwoCyclesOfTheTimeout) {
  Rig rig;
  ASSERT_GT(rig.enable(), 0);
  for (int i = 0; i < 10; ++i) rig.hold();
  rig.drive(5).silenceHeartbeat(true);
  const TimeNs last = rig.master->drive(5).last_heartbeat_ns;
  int k = 0;
  while (!(rig.master->faults().bits & kJointHeartbeatLost) && k < 100) {
    rig.hold();
    ++k;
  }
  ASSERT_TRUE(rig.master->faults().bits & kJointHeartbeatLost);
  // The read that saw it ran at now - one period.
  const TimeNs seen = rig.clock.now() - kPeriod;
  const TimeNs deadline = last + rig.config.heartbeat_timeout_ms * kNsPerMs;
  EXPECT_GT(seen, deadline);
  EXPECT_LE(seen - deadline, 2 * kPeriod);
  EXPECT_EQ(rig.master->faults().joint_mask, 1u << 5);
}

TEST(CanOpenMaster, DeadDriveIsFeedbackLostWithinTwoCyclesOfItsFirstMissedSync) {
  Rig rig;
  ASSERT_GT(rig.enable(), 0);
  rig.drive(2).silence(true);
  // Cycle 1 still reads the answer to the SYNC before the drive died; the SYNC of cycle 1 is
  // the first one it misses, and one missing answer is tolerated (feedback_timeout_cycles).
  const int k = cyclesUntil(rig, kJointFeedbackLost);
  EXPECT_GE(k, 2);
  EXPECT_LE(k, 1 + 2);
}

TEST(CanOpenMaster, ASilentDrivesVelocityIsNotKnownOnceItsFeedbackIsStale) {
  Rig rig;
  ASSERT_GT(rig.enable(), 0);
  rig.hold();
  for (int j = 0; j < kJointCount; ++j) EXPECT_TRUE(std::isfinite(rig.state.qd_rad_s[j])) << j;
  rig.drive(4).silence(true);
  // Within the tolerated missing answers the last report stands; past them (the cycle that
  // raises feedback_lost) joint 5's velocity is NaN, the others' are still reported.
  bool was_known_until_the_fault = true;
  for (int k = 0; k < 10 && !(rig.master->faults().bits & kJointFeedbackLost); ++k) {
    rig.hold();
    if (!(rig.master->faults().bits & kJointFeedbackLost)) was_known_until_the_fault &= std::isfinite(rig.state.qd_rad_s[4]);
  }
  ASSERT_TRUE(rig.master->faults().bits & kJointFeedbackLost);
  EXPECT_TRUE(was_known_until_the_fault);
  EXPECT_TRUE(std::isnan(rig.state.qd_rad_s[4]));
  for (int j = 0; j < kJointCount; ++j) {
    if (j == 4) continue;
    EXPECT_TRUE(std::isfinite(rig.state.qd_rad_s[j])) << j;
  }
  // The angle keeps the last report: where the arm was last seen.
  EXPECT_TRUE(std::isfinite(rig.state.q_rad[4]));
}

TEST(CanOpenMaster, BusOffWithinOneCycleAndTheDrivesStopOnTheirOwn) {
  Rig rig;
  ASSERT_GT(rig.enable(), 0);
  rig.bus.setState(CanBusState::kBusOff);
  const int k = cyclesUntil(rig, kJointBusOff);
  EXPECT_EQ(k, 1);
  EXPECT_EQ(rig.master->power(), JointPower::kFault);
  // No SYNC reaches the drives: after their SYNC timeout they quick-stop (0x6007 = 3).
  for (int i = 0; i < 20; ++i) rig.hold();
  for (int j = 0; j < kJointCount; ++j) EXPECT_NE(rig.drive(j).state(), cia402::State::kOperationEnabled) << j;
}

TEST(CanOpenMaster, QuickStopThenDisable) {
  Rig rig;
  ASSERT_GT(rig.enable(), 0);
  rig.master->quickStop();
  rig.hold();
  EXPECT_EQ(rig.master->power(), JointPower::kStopping);
  for (int i = 0; i < 10; ++i) rig.hold();
  EXPECT_EQ(rig.master->power(), JointPower::kStopped);
  for (int j = 0; j < kJointCount; ++j) EXPECT_EQ(rig.drive(j).state(), cia402::State::kSwitchOnDisabled);
  rig.master->disable();
  rig.hold();
  rig.hold();
  EXPECT_EQ(rig.master->power(), JointPower::kDisabled);
}

TEST(CanOpenMaster, FollowingErrorOnAJumpAndSetpointRange) {
  Rig rig;
  ASSERT_GT(rig.enable(), 0);
  for (int j = 0; j < kJointCount; ++j) rig.drive(j).setMaxStep(100000);
  Joints q = rig.state.q_rad;
  q[0] += 0.5;  // ~1.3 million counts in one cycle
  rig.cycle(q);
  const int k = cyclesUntil(rig, kJointDriveFault);
  EXPECT_GE(k, 1);
  EXPECT_LE(k, 2);
  EXPECT_EQ(rig.master->faults().emcy_code, 0x8611);

  Rig rig2;
  ASSERT_GT(rig2.enable(), 0);
  Joints far = rig2.state.q_rad;
  far[4] = 1e4;  // 2.7e10 counts: does not fit
  rig2.bus.advance(rig2.clock.now());
  rig2.master->read(&rig2.state);
  const std::int32_t before = rig2.drive(4).target();
  EXPECT_FALSE(rig2.master->command(far));
  EXPECT_TRUE(rig2.master->faults().bits & kJointSetpointRange);
  EXPECT_EQ(rig2.drive(4).target(), before);  // nothing of it reached the drive
  Joints nan = rig2.state.q_rad;
  nan[1] = std::nan("");
  EXPECT_FALSE(rig2.master->command(nan));
}

TEST(CanOpenMaster, RefusedConfigurationNamesJointObjectAndAbortCode) {
  Rig rig;
  rig.drive(2).refuseSdo(0x1A00);
  EXPECT_EQ(rig.enable(100), -1);
  EXPECT_EQ(rig.master->power(), JointPower::kFault);
  EXPECT_TRUE(rig.master->faults().bits & kJointConfigFailed);
  const std::string why = rig.master->detail();
  EXPECT_NE(why.find("joint 3 (node 3)"), std::string::npos) << why;
  EXPECT_NE(why.find("TPDO1"), std::string::npos) << why;
  EXPECT_NE(why.find("0x06020000"), std::string::npos) << why;
}

TEST(CanOpenMaster, MissingDriveTimesOutAtBoot) {
  Rig rig;
  rig.drive(4).silence(true);
  rig.master->enable();
  for (int k = 0; k < 600 && !(rig.master->faults().bits & kJointConfigFailed); ++k) rig.hold();
  const std::string why = rig.master->detail();
  EXPECT_NE(why.find("joint 5 (node 5): no boot-up"), std::string::npos) << why;
}

TEST(CanOpenMaster, FaultResetAndReEnable) {
  Rig rig;
  ASSERT_GT(rig.enable(), 0);
  rig.drive(0).injectFault(0x7500);
  ASSERT_GT(cyclesUntil(rig, kJointDriveFault), 0);
  rig.master->quickStop();
  for (int i = 0; i < 10; ++i) rig.hold();
  rig.master->resetFaults();
  for (int i = 0; i < 5; ++i) rig.hold();
  EXPECT_EQ(rig.master->faults().bits, 0u);
  EXPECT_EQ(rig.drive(0).state(), cia402::State::kSwitchOnDisabled);
  ASSERT_GT(rig.enable(), 0) << rig.master->detail();
}

}  // namespace
}  // namespace vgfc::hal
