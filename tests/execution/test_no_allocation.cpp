// The executor's step() allocates only when a command starts (planning); every other
// period, trajectory, servo phase, gripper wait and hold, allocates nothing: counted with a
// replaced global operator new while a full thesis-timing cycle runs.
// GCC sees the replaced operator delete's free() inlined into std::allocator and takes
// it for a mismatch with new; both sides here are malloc/free.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
#include <cstdlib>
#include <new>

#include "catch.hpp"
#include "cell_loop.hpp"

// Under AddressSanitizer the runtime owns operator new (allocations made before or beside
// the replacement meet its free() as a mismatch), and counting allocations there says
// nothing about the Release build: the test runs in the plain builds only.
#if !defined(STACKPICK_TEST_SANITIZED)

namespace {
bool g_counting = false;
long g_allocations = 0;
}  // namespace

void* operator new(std::size_t n) {
  if (g_counting) ++g_allocations;
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

using namespace stackpick;
using cell_loop::Timing;

TEST_CASE("the executor allocates only when a command starts", "[execution][executor]") {
  const Timing timing = GENERATE(Timing::Thesis, Timing::JointLimits);
  cell_loop::Loop loop(timing, 0.002);
  long steps = 0, allocating_steps = 0;
  std::uint32_t last_id = 0;
  while (loop.t < 60 && loop.cycle.stacks_placed() < 1) {
    loop.robot.advance(loop.t);
    loop.gripper.advance(loop.t);
    const JointStated js = loop.robot.read();
    PerceptionInputd per;
    if (loop.last.state == CycleState::WaitingForStack) {
      if (!loop.spawned) {
        loop.spawned = true;
        loop.t_spawn = loop.t;
      }
      if (loop.t - loop.t_spawn >= 1.0) {
        NotchObservationd n;
        n.time = loop.t;
        n.position = Eigen::Vector3d(0.672, loop.notch_y(loop.t), 0.105);
        n.position_std = 0.0005;
        ConveyorEstimated c;
        c.velocity = Eigen::Vector3d(0, loop.belt, 0);
        per.notch = n;
        per.conveyor = c;
        per.stack_thickness = 0.155;
      }
    } else {
      loop.spawned = false;
    }
    loop.last = loop.cycle.step(CycleInputd{loop.t, per, loop.ex.robot});
    const bool starts = loop.last.command.id != last_id;
    last_id = loop.last.command.id;
    const GripperStated gs = loop.gripper.read();
    g_allocations = 0;
    g_counting = true;
    loop.ex = loop.exec.step(ExecutorInputd{loop.t, js, gs}, loop.last);
    g_counting = false;
    if (!starts) {
      ++steps;
      allocating_steps += g_allocations > 0 ? 1 : 0;
    }
    loop.robot.send(loop.ex.command);
    loop.gripper.command(loop.ex.gripper);
    loop.t += loop.dt;
  }
  CHECK(loop.cycle.stacks_placed() == 1);
  CHECK(steps > 5000);  // periods (12.6 s to the release at the joint limits, 33 s in the thesis timing)
  CHECK(allocating_steps == 0);
}

#endif  // !STACKPICK_TEST_SANITIZED
