// Playback of a planned path: linear joint interpolation between waypoints, each motion
// timed by its largest joint difference at `speed` rad/s (so the arm moves as a real one
// with a joint-speed limit would, and long motions take longer).
import { lerpJoints } from './kinematics.js';

const MIN_SEGMENT_S = 0.05;

export class Timeline {
  constructor(waypoints, speed = 1.0) {
    this.q = waypoints.map((w) => w.joints);
    this.setSpeed(speed);
  }

  setSpeed(speed) {
    this.speed = speed;
    this.starts = [0];
    for (let k = 0; k + 1 < this.q.length; k++) {
      const a = this.q[k], b = this.q[k + 1];
      const step = Math.max(0, ...a.map((v, i) => Math.abs(b[i] - v)));
      this.starts.push(this.starts[k] + Math.max(MIN_SEGMENT_S, step / speed));
    }
    this.duration = this.starts[this.starts.length - 1];
  }

  /** The configuration at time `t` (seconds, clamped to [0, duration]). */
  at(t) {
    if (this.q.length === 1) return this.q[0].slice();
    t = Math.min(Math.max(t, 0), this.duration);
    let k = 0;
    while (k + 2 < this.starts.length && this.starts[k + 1] <= t) k++;
    const s = (t - this.starts[k]) / (this.starts[k + 1] - this.starts[k]);
    return lerpJoints(this.q[k], this.q[k + 1], Math.min(Math.max(s, 0), 1));
  }
}

/** Dense configurations along the path (each motion cut into steps of at most `maxStep` rad). */
export function densify(waypoints, maxStep = 0.02) {
  const out = [];
  for (let k = 0; k + 1 < waypoints.length; k++) {
    const a = waypoints[k].joints, b = waypoints[k + 1].joints;
    const step = Math.max(0, ...a.map((v, i) => Math.abs(b[i] - v)));
    const n = Math.max(1, Math.ceil(step / maxStep));
    for (let s = 0; s < n; s++) out.push(lerpJoints(a, b, s / n));
  }
  out.push(waypoints[waypoints.length - 1].joints.slice());
  return out;
}
