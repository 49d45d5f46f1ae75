// Forward kinematics, the same models as the service's core.
//
// DH robots (core/src/robot/fk.rs): frame 0 is the world, frame k the pose after k link
// transforms, and the links are capsules between consecutive frame origins.
//
// modified (Craig): T_i = Rx(alpha) Dx(a) Rz(theta) Dz(d)
// standard:         T_i = Rz(theta) Dz(d) Dx(a) Rx(alpha)
// with theta = q_i + theta_offset.
//
// Tree robots (URDF; the model of GET /v1/scenes/{id}/robot): link frame = parent frame *
// (origin, rotation) * motion, the motion a rotation by q[joint] about `axis` (revolute,
// continuous) or a translation by q[joint] along it (prismatic); link 0 is the base.

const PI = Math.PI;
const H = PI / 2;

/** Built-in robots, as the service's presets (core/src/robot/mod.rs). */
export const PRESETS = {
  'pi-5dof': {
    convention: 'modified',
    joints: [
      { alpha: 0, a: 0, d: 10.3, min: -PI, max: PI },
      { alpha: H, a: 0, d: 0, min: 0, max: PI },
      { alpha: 0, a: 10.3, d: 0, min: -PI, max: PI },
      { alpha: 0, a: 12.7, d: 0, min: -1.5 * PI, max: H },
      { alpha: -H, a: 0, d: 11.5, min: -PI, max: PI },
    ],
    link_radius: 1.0,
  },
};

/**
 * The DH robot of a scene's `robot` field (a preset name or a DH object), with
 * `radius` expanded to one number per link; throws on an unknown preset.
 */
export function resolveRobot(robot) {
  const dh = typeof robot === 'string' ? PRESETS[robot] : robot;
  if (!dh || !Array.isArray(dh.joints)) {
    throw new Error(`unknown robot ${JSON.stringify(robot)}`);
  }
  const n = dh.joints.length;
  const lr = dh.link_radius ?? 0;
  const radius = Array.isArray(lr)
    ? (lr.length === 1 ? new Array(n).fill(lr[0]) : lr.slice(0, n))
    : new Array(n).fill(lr);
  const joints = dh.joints.map((j) => ({
    alpha: j.alpha ?? 0,
    a: j.a ?? 0,
    d: j.d ?? 0,
    theta_offset: j.theta_offset ?? 0,
    min: j.min ?? -PI,
    max: j.max ?? PI,
  }));
  return { kind: 'dh', convention: dh.convention ?? 'modified', joints, radius, dof: n, reach: reach(joints) };
}

function reach(joints) {
  return joints.reduce((s, j) => s + Math.abs(j.a) + Math.abs(j.d), 0);
}

// 3x3 row-major rotation matrices as arrays of 9 numbers.
function mul(A, B) {
  const C = new Array(9);
  for (let r = 0; r < 3; r++) {
    for (let c = 0; c < 3; c++) {
      C[3 * r + c] = A[3 * r] * B[c] + A[3 * r + 1] * B[3 + c] + A[3 * r + 2] * B[6 + c];
    }
  }
  return C;
}

function apply(A, v) {
  return [
    A[0] * v[0] + A[1] * v[1] + A[2] * v[2],
    A[3] * v[0] + A[4] * v[1] + A[5] * v[2],
    A[6] * v[0] + A[7] * v[1] + A[8] * v[2],
  ];
}

function local(conv, j, q) {
  const th = q + j.theta_offset;
  const ct = Math.cos(th), st = Math.sin(th);
  const ca = Math.cos(j.alpha), sa = Math.sin(j.alpha);
  if (conv === 'standard') {
    return {
      R: [ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0, sa, ca],
      p: [j.a * ct, j.a * st, j.d],
    };
  }
  return {
    R: [ct, -st, 0, ca * st, ca * ct, -sa, sa * st, sa * ct, ca],
    p: [j.a, -sa * j.d, ca * j.d],
  };
}

/**
 * Frames of `q` for `robot` (from resolveRobot or treeRobot), `{ origin, R }` with the
 * rotation row-major: a DH robot's `dof + 1` frames (the end effector is the last
 * origin), a tree robot's link poses (linkPoses).
 */
export function frames(robot, q) {
  if (robot.kind === 'tree') return linkPoses(robot, q);
  let R = [1, 0, 0, 0, 1, 0, 0, 0, 1];
  let p = [0, 0, 0];
  const out = [{ origin: p, R }];
  for (let i = 0; i < robot.dof; i++) {
    const t = local(robot.convention, robot.joints[i], q[i] ?? 0);
    const dp = apply(R, t.p);
    p = [p[0] + dp[0], p[1] + dp[1], p[2] + dp[2]];
    R = mul(R, t.R);
    out.push({ origin: p, R });
  }
  return out;
}

/** Frame origins of `q`: a DH robot's `dof + 1` points (world origin first, end effector last), a tree robot's link origins. */
export function origins(robot, q) {
  return frames(robot, q).map((f) => f.origin);
}

/** The end-effector point of `q`: the last DH frame's origin, or the tip link's. */
export function endEffector(robot, q) {
  if (robot.kind === 'tree') return linkPoses(robot, q)[robot.tip].origin;
  const o = origins(robot, q);
  return o[o.length - 1];
}

/** Row-major rotation matrix to a unit quaternion [w, x, y, z]. */
export function quaternion(R) {
  const [m00, m01, m02, m10, m11, m12, m20, m21, m22] = R;
  const tr = m00 + m11 + m22;
  let w, x, y, z;
  if (tr > 0) {
    const s = Math.sqrt(tr + 1) * 2;
    w = s / 4; x = (m21 - m12) / s; y = (m02 - m20) / s; z = (m10 - m01) / s;
  } else if (m00 > m11 && m00 > m22) {
    const s = Math.sqrt(1 + m00 - m11 - m22) * 2;
    w = (m21 - m12) / s; x = s / 4; y = (m01 + m10) / s; z = (m02 + m20) / s;
  } else if (m11 > m22) {
    const s = Math.sqrt(1 + m11 - m00 - m22) * 2;
    w = (m02 - m20) / s; x = (m01 + m10) / s; y = s / 4; z = (m12 + m21) / s;
  } else {
    const s = Math.sqrt(1 + m22 - m00 - m11) * 2;
    w = (m10 - m01) / s; x = (m02 + m20) / s; y = (m12 + m21) / s; z = s / 4;
  }
  return w < 0 ? [-w, -x, -y, -z] : [w, x, y, z];
}

/** Linear joint interpolation between two configurations, `s` in [0, 1]. */
export function lerpJoints(a, b, s) {
  return a.map((v, i) => v + (b[i] - v) * s);
}

// ---------- tree robots ----------

/** The service's URDF presets (core/src/robot/preset.rs). */
export const URDF_PRESETS = ['panda', 'ur5'];

/** Whether a scene's `robot` field is a URDF robot (a URDF preset or `{ urdf, ... }`). */
export function isUrdfRobot(robot) {
  if (typeof robot === 'string') return URDF_PRESETS.includes(robot);
  return !!robot && typeof robot === 'object' && typeof robot.urdf === 'string';
}

/**
 * The robot of a model answer (GET /v1/scenes/{id}/robot): `{ kind: 'tree', model, dof,
 * joints: [{ name, min, max }], tip, reach }`, `reach` bounding the distance of any link
 * origin from the base (the sum of every link offset and prismatic travel) plus the
 * largest shape; throws on an answer without links.
 */
export function treeRobot(model) {
  if (!model || !Array.isArray(model.links) || !model.links.length) {
    throw new Error('the robot model has no links');
  }
  const joints = model.joint_names.map((name, i) => ({ name, min: model.limits[i][0], max: model.limits[i][1] }));
  let reach = 0;
  for (const l of model.links) {
    reach += Math.hypot(...l.origin);
    if (l.joint_type === 'prismatic') reach += Math.max(Math.abs(joints[l.joint].min), Math.abs(joints[l.joint].max));
  }
  const size = (s) => Math.hypot(...s.origin) + (s.radius ?? 0)
    + Math.hypot(...(s.size ?? [0, 0, 0])) / 2 + (s.length ?? 0) / 2
    + Math.max(0, ...[s.a, s.b, ...(s.points ?? [])].filter(Boolean).map((p) => Math.hypot(...p)));
  reach += Math.max(0, ...(model.shapes ?? []).map(size));
  return { kind: 'tree', model, dof: joints.length, joints, tip: model.tip, reach };
}

/** The row-major rotation of a unit quaternion [w, x, y, z]. */
export function rotationMatrix([w, x, y, z]) {
  return [
    1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
    2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
    2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y),
  ];
}

function axisAngle(axis, angle) {
  const h = angle / 2;
  const s = Math.sin(h);
  return rotationMatrix([Math.cos(h), axis[0] * s, axis[1] * s, axis[2] * s]);
}

/**
 * Every link's pose `{ origin, R }` (rotation row-major) in the base frame for joint
 * vector `q`, in the model's link order (parents first): parent * origin * motion.
 */
export function linkPoses(robot, q) {
  const out = [];
  for (const l of robot.model.links) {
    let R = rotationMatrix(l.rotation);
    let p = l.origin;
    if (l.joint !== null && l.joint !== undefined) {
      const v = q[l.joint] ?? 0;
      if (l.joint_type === 'prismatic') {
        const d = apply(R, l.axis.map((x) => x * v));
        p = [p[0] + d[0], p[1] + d[1], p[2] + d[2]];
      } else {
        R = mul(R, axisAngle(l.axis, v));
      }
    }
    if (l.parent === null || l.parent === undefined) {
      out.push({ origin: p, R });
    } else {
      const parent = out[l.parent];
      const d = apply(parent.R, p);
      out.push({ origin: [parent.origin[0] + d[0], parent.origin[1] + d[1], parent.origin[2] + d[2]], R: mul(parent.R, R) });
    }
  }
  return out;
}
