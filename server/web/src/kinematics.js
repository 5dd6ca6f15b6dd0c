// The arm of a plan, recomputed in the page from the response alone: forward kinematics of the
// chain of elementary transforms (openapi.yaml, ElementaryTransform), the collision spheres, the
// joints along the executed motion (linear in time between steps, as the robot runs them) and
// the clearance to every obstacle kind. Lengths in metres, angles in radians.

const AXES = { x: 0, y: 1, z: 2 };

function rotate(R, axis, angle) {
  const c = Math.cos(angle), s = Math.sin(angle);
  const k = AXES[axis], i = (k + 1) % 3, j = (k + 2) % 3;
  // R * rot(axis, angle): columns i and j turn in their plane.
  const out = R.slice();
  for (let r = 0; r < 3; ++r) {
    const a = R[3 * r + i], b = R[3 * r + j];
    out[3 * r + i] = c * a + s * b;
    out[3 * r + j] = -s * a + c * b;
  }
  return out;
}

// Frames 0..chain.length: frame i is the product of the chain's first i transforms (frame 0 the
// base). Each is {R: row-major 3x3, p: [x, y, z]}.
export function chainFrames(chain, q) {
  let R = [1, 0, 0, 0, 1, 0, 0, 0, 1];
  let p = [0, 0, 0];
  const frames = [{ R, p }];
  for (const t of chain) {
    const driven = Number.isInteger(t.joint) && t.joint >= 0;
    if (t.type === 'rotation') {
      const angle = (t.offset ?? 0) + (driven ? (t.sign ?? 1) * q[t.joint] : 0);
      R = rotate(R, t.axis, angle);
    } else {
      const d = (t.value ?? 0) + (driven ? (t.sign ?? 1) * q[t.joint] : 0);
      const k = AXES[t.axis];
      p = [p[0] + R[k] * d, p[1] + R[3 + k] * d, p[2] + R[6 + k] * d];
    }
    frames.push({ R, p });
  }
  return frames;
}

export function toWorld(frame, local) {
  const { R, p } = frame;
  return [
    p[0] + R[0] * local[0] + R[1] * local[1] + R[2] * local[2],
    p[1] + R[3] * local[0] + R[4] * local[1] + R[5] * local[2],
    p[2] + R[6] * local[0] + R[7] * local[1] + R[8] * local[2],
  ];
}

// The arm at joint angles q: its frames, its collision spheres in the world and its tool point.
export function armPose(arm, q) {
  const frames = chainFrames(arm.chain, q);
  const spheres = (arm.collision_spheres ?? []).map((s) => ({
    center: toWorld(frames[s.frame], s.center),
    radius: s.radius,
  }));
  return { frames, spheres, tool: frames[frames.length - 1].p };
}

// Joint angles at s in [0, steps] (s counts steps; fractions interpolate linearly, as executed).
export function jointsAt(plan, s) {
  const last = plan.joints.length - 1;
  const clamped = Math.min(Math.max(s, 0), last);
  const i = Math.min(Math.floor(clamped), Math.max(last - 1, 0));
  const f = last === 0 ? 0 : clamped - i;
  const a = plan.joints[i], b = plan.joints[Math.min(i + 1, last)];
  return a.map((v, j) => v + f * (b[j] - v));
}

const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const norm = (a) => Math.sqrt(dot(a, a));

// Rotates v by the conjugate of the unit quaternion [w, x, y, z] (world -> box frame).
function unrotate(qt, v) {
  const [w, x, y, z] = qt;
  const u = [-x, -y, -z];
  const t = [2 * (u[1] * v[2] - u[2] * v[1]), 2 * (u[2] * v[0] - u[0] * v[2]), 2 * (u[0] * v[1] - u[1] * v[0])];
  return [
    v[0] + w * t[0] + (u[1] * t[2] - u[2] * t[1]),
    v[1] + w * t[1] + (u[2] * t[0] - u[0] * t[2]),
    v[2] + w * t[2] + (u[0] * t[1] - u[1] * t[0]),
  ];
}

// Signed distance from a point to an obstacle's surface (negative inside).
export function obstacleDistance(obstacle, point) {
  const type = obstacle.type ?? 'sphere';
  if (type === 'sphere') return norm(sub(point, obstacle.center)) - obstacle.radius;
  if (type === 'plane') {
    const n = obstacle.normal;
    return dot(sub(point, obstacle.point), n) / norm(n);
  }
  const local = unrotate(obstacle.orientation ?? [1, 0, 0, 0], sub(point, obstacle.center));
  const q = local.map((v, k) => Math.abs(v) - obstacle.size[k] / 2);
  const outside = norm(q.map((v) => Math.max(v, 0)));
  return outside + Math.min(Math.max(q[0], q[1], q[2]), 0);
}

// The bodies a plan keeps clear under its collision setting: every collision sphere for model
// "arm", the tool point (radius 0) for "end_effector".
export function bodies(plan, pose) {
  if (plan.collision?.model === 'end_effector') return [{ center: pose.tool, radius: 0, index: -1 }];
  return pose.spheres.map((s, index) => ({ ...s, index }));
}

// Smallest clearance over the plan's bodies and obstacles at joint angles q, and where.
export function clearanceAt(plan, q) {
  const pose = armPose(plan.arm, q);
  let best = { clearance: Infinity, body: -1, obstacle: -1 };
  for (const body of bodies(plan, pose)) {
    plan.obstacles.forEach((obstacle, k) => {
      const c = obstacleDistance(obstacle, body.center) - body.radius;
      if (c < best.clearance) best = { clearance: c, body: body.index, obstacle: k };
    });
  }
  return best;
}

// s values from 0 to steps with `perStep` samples in each step (the step ends included).
export function sampleGrid(steps, perStep) {
  const out = [];
  for (let i = 0; i <= steps * perStep; ++i) out.push(i / perStep);
  return out;
}
