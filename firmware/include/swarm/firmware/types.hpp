// Scalar type and the fixed sizes of the flight core. Everything in the core is sized at compile time
// from these constants so that nothing is ever allocated; a configuration may use less (a shorter
// horizon, fewer move blocks) but never more.
#pragma once

#include <cstdint>

namespace swarm::fw {

// float32 everywhere: the STM32F4 FPU is single precision, and the host uses the same type so that
// host tests and benchmarks see the numbers the MCU will compute.
using Real = float;

// Per-axis estimator/controller state: position, velocity, acceleration, acceleration caused by the
// input (first-order lag), disturbance acceleration (random walk). Thesis eq. (40).
inline constexpr int kStates = 5;
// The augmented state used for prediction adds a constant 1 that carries the affine term (gravity).
inline constexpr int kAugStates = kStates + 1;
// Longest prediction horizon in control steps (200 x 11.4 ms = 2.28 s, thesis table 7.1).
inline constexpr int kHorizon = 200;
// Most decision variables of one axis' QP after move blocking (thesis ch. 7.2.3).
inline constexpr int kBlocks = 20;

// The three translational axes the core controls; yaw is handled separately (2-state model).
enum class Axis : std::uint8_t { kX = 0, kY = 1, kZ = 2 };
inline constexpr int kAxes = 3;

// The core's one clamp (std::clamp would pull <algorithm> into every MCU translation unit).
constexpr Real clamp(Real v, Real lo, Real hi) { return v < lo ? lo : (v > hi ? hi : v); }

// Indices into the per-axis state vector.
inline constexpr int kPos = 0;
inline constexpr int kVel = 1;
inline constexpr int kAcc = 2;
inline constexpr int kAccInput = 3;
inline constexpr int kAccDisturbance = 4;

}  // namespace swarm::fw
