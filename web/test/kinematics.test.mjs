// FK against the service's documented values (api/examples/response-fk.json) and docs/design.md ("Corrections to the paper", 1).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { resolveRobot, frames, endEffector, quaternion } from '../src/kinematics.js';

const ex = (f) => JSON.parse(readFileSync(new URL(`../../api/examples/${f}`, import.meta.url)));

test('pi-5dof FK matches the example FK response frame by frame', () => {
  const req = ex('fk.json');
  const res = ex('response-fk.json');
  const fr = frames(resolveRobot(req.robot), req.joints);
  assert.equal(fr.length, res.frames.length);
  fr.forEach((f, k) => {
    f.origin.forEach((v, i) => assert.ok(Math.abs(v - res.frames[k].origin[i]) < 1e-3, `frame ${k}`));
    const q = quaternion(f.R);
    const r = res.frames[k].rotation;
    // q and -q are the same rotation
    const dot = Math.abs(q.reduce((s, v, i) => s + v * r[i], 0));
    assert.ok(dot > 1 - 1e-5, `frame ${k} rotation ${q} vs ${r}`);
  });
});

test("the paper's start and goal are about (5, 10, 20) and (0, 20, 0)", () => {
  const arm = resolveRobot('pi-5dof');
  const s = endEffector(arm, [1.11, 1.23, -0.13, -4.07, 0]);
  const g = endEffector(arm, [1.57, 1.02, -1.82, -1.82, 0]);
  [5, 10, 20].forEach((v, i) => assert.ok(Math.abs(s[i] - v) < 0.05));
  [0, 20, 0].forEach((v, i) => assert.ok(Math.abs(g[i] - v) < 0.05));
});

test('standard DH: a planar two-link arm', () => {
  const arm = resolveRobot({
    convention: 'standard',
    joints: [{ alpha: 0, a: 1, d: 0, min: -3, max: 3 }, { alpha: 0, a: 1, d: 0, min: -3, max: 3 }],
    link_radius: [0.1, 0.1],
  });
  const p = endEffector(arm, [Math.PI / 2, -Math.PI / 2]);
  [1, 1, 0].forEach((v, i) => assert.ok(Math.abs(p[i] - v) < 1e-12));
});
