import { test } from 'node:test';
import assert from 'node:assert/strict';
import { Timeline, densify } from '../src/animation.js';

const wps = [{ joints: [0, 0] }, { joints: [1, 0] }, { joints: [1, -0.5] }];

test('timeline: segment times follow the largest joint difference', () => {
  const t = new Timeline(wps, 1);
  assert.deepEqual(t.starts, [0, 1, 1.5]);
  assert.deepEqual(t.at(0.5), [0.5, 0]);
  assert.deepEqual(t.at(1.25), [1, -0.25]);
  assert.deepEqual(t.at(9), [1, -0.5]);
  t.setSpeed(2);
  assert.equal(t.duration, 0.75);
});

test('densify keeps the waypoints and bounds the step', () => {
  const d = densify(wps, 0.1);
  assert.deepEqual(d[0], [0, 0]);
  assert.deepEqual(d[d.length - 1], [1, -0.5]);
  for (let i = 1; i < d.length; i++) {
    assert.ok(Math.max(...d[i].map((v, j) => Math.abs(v - d[i - 1][j]))) <= 0.1 + 1e-12);
  }
});
