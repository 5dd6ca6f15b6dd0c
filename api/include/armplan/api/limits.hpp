#pragma once
// Every bound the request contract enforces, in one place. openapi.yaml (minimum / maximum /
// maxItems) and api/README.md document the same numbers; tests/api checks that the schema and the
// parser agree. Bounds exist so that a request can never make the service allocate or compute
// without limit: anything sized by a request number is checked here before it is allocated.

#include <cstddef>

#include "armplan/solver/collision.hpp"
#include "armplan/solver/kinematics.hpp"

namespace armplan::api::limits {

// Transport. The CLI applies the same cap to files and stdin.
inline constexpr std::size_t kMaxBodyBytes = 1 << 20;  // 1 MiB; a 100-obstacle request is ~10 KiB
inline constexpr int kMaxJsonDepth = 32;               // the schema itself needs 5 levels

// Arm.
inline constexpr int kMinJoints = 1;
inline constexpr int kMaxJoints = armplan::kMaxJoints;  // 7
inline constexpr std::size_t kMaxChainTransforms = 64;
inline constexpr std::size_t kPuma560LinkCount = 6;
inline constexpr double kMaxAngleRad = 100.0;        // |start|, |joint limits|, |chain offsets|
inline constexpr double kMaxVelocityRadS = 100.0;    // |velocity limits|
inline constexpr double kMaxAccelerationRadS2 = 10000.0;  // acceleration_max in (0, this]
inline constexpr double kMaxLengthM = 100.0;         // |coordinates|, |link lengths|, |chain translations|
inline constexpr std::size_t kMaxCollisionSpheres = 64;  // arm.collision_spheres items; radius in [0, kMaxRadiusM]
inline constexpr std::size_t kMaxSelfCollisionIgnore = 256;  // arm.self_collision_ignore items (link pairs)
inline constexpr std::size_t kMaxUrdfBytes = 524288;      // arm.urdf (512 KiB), within the body's 1 MiB

// Scene.
inline constexpr std::size_t kMaxObstacles = 100;
inline constexpr double kMaxRadiusM = 100.0;  // radius in (0, kMaxRadiusM]
// Box sizes are in (0, kMaxLengthM]. A box's orientation [w, x, y, z] must have norm 1 within this
// (so each component lies within 1 + kUnitTolerance); the parser then scales it to norm 1.
inline constexpr double kUnitTolerance = 1e-6;
// A plane's normal must be at least this long; the parser scales it to length 1.
inline constexpr double kMinNormalLength = 1e-9;

// Collision setting.
inline constexpr int kMaxSubsteps = 64;  // collision.substeps in [1, kMaxSubsteps]; absent = automatic
static_assert(kMaxSubsteps == armplan::kMaxSubsteps, "the contract's bound is the solver's");
// Clearance rows (steps x samples per step x bodies x obstacles) of one NLP; refused beyond.
inline constexpr double kMaxClearanceRows = 400000;
static_assert(kMaxClearanceRows == armplan::kMaxClearanceRows, "the contract's bound is the solver's");

// Discretisation and weights.
inline constexpr double kMaxDtS = 10.0;                // dt in (0, kMaxDtS]
inline constexpr double kMaxWeight = 1e6;              // Q, R, Q_terminal entries in [0, kMaxWeight]
inline constexpr double kMaxTerminalTimeS = 600.0;     // terminal_time in (0, kMaxTerminalTimeS]
inline constexpr int kMaxDirectSteps = 1000;           // K = direct_horizon_steps(T, dt) in [1, kMaxDirectSteps]

// MPC.
inline constexpr int kMaxHorizon = 200;                // horizon in [1, kMaxHorizon]
inline constexpr int kMaxMpcSteps = 10000;             // max_steps in [1, kMaxMpcSteps]
inline constexpr double kMaxStopDistanceM = 10.0;      // stop_distance in (0, kMaxStopDistanceM]
inline constexpr double kMaxStopAngleRad = 3.141592653589793;  // stop_angle in (0, pi]
inline constexpr double kMaxTerminalWeight = 1e6;      // terminal_weight in [0, kMaxTerminalWeight]

// Solver.
inline constexpr double kMinTolerance = 1e-12;         // tolerance in [kMinTolerance, kMaxTolerance]
inline constexpr double kMaxTolerance = 1e-1;
inline constexpr int kMaxIterations = 100000;          // max_iterations in [1, kMaxIterations]
inline constexpr double kMinTimeLimitMs = 1.0;         // time_limit_ms in [kMinTimeLimitMs, kMaxTimeLimitMs]
inline constexpr double kMaxTimeLimitMs = 60000.0;
inline constexpr int kMaxStarts = 16;                  // max_starts in [1, kMaxStarts]
inline constexpr double kMaxObstacleMarginM = 0.1;     // obstacle_margin in [0, kMaxObstacleMarginM]

}  // namespace armplan::api::limits
