// FK against the service's documented values (api/examples/response-fk.json) and docs/design.md ("Corrections to the paper", 1);
// tree FK against the service's POST /v1/fk for the Panda (numbers pasted from a running service).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { resolveRobot, frames, endEffector, quaternion, treeRobot, linkPoses, isUrdfRobot } from '../src/kinematics.js';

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

// The Panda's model as GET /v1/scenes/{id}/robot answers it (links; shapes left out).
const PANDA = {
  joint_names: ["panda_joint1", "panda_joint2", "panda_joint3", "panda_joint4", "panda_joint5", "panda_joint6", "panda_joint7"],
  limits: [[-2.9671, 2.9671], [-1.8326, 1.8326], [-2.9671, 2.9671], [-3.1416, 0.0873], [-2.9671, 2.9671], [-0.0873, 3.8223], [-2.9671, 2.9671]],
  tip: 7,
  links: [
    {"name": "panda_link0", "parent": null, "origin": [0.0, 0.0, 0.0], "rotation": [1.0, 0.0, 0.0, 0.0], "joint": null, "joint_type": "fixed"},
    {"name": "panda_link1", "parent": 0, "origin": [0.0, 0.0, 0.333], "rotation": [1.0, 0.0, 0.0, 0.0], "joint": 0, "joint_type": "revolute", "axis": [0.0, 0.0, 1.0]},
    {"name": "panda_link2", "parent": 1, "origin": [0.0, 0.0, 0.0], "rotation": [0.7071067811882787, -0.7071067811848163, 0.0, 0.0], "joint": 1, "joint_type": "revolute", "axis": [0.0, 0.0, 1.0]},
    {"name": "panda_link3", "parent": 2, "origin": [0.0, -0.316, 0.0], "rotation": [0.7071067811882787, 0.7071067811848163, 0.0, 0.0], "joint": 2, "joint_type": "revolute", "axis": [0.0, 0.0, 1.0]},
    {"name": "panda_link4", "parent": 3, "origin": [0.0825, 0.0, 0.0], "rotation": [0.7071067811882787, 0.7071067811848163, 0.0, 0.0], "joint": 3, "joint_type": "revolute", "axis": [0.0, 0.0, 1.0]},
    {"name": "panda_link5", "parent": 4, "origin": [-0.0825, 0.384, 0.0], "rotation": [0.7071067811882787, -0.7071067811848163, 0.0, 0.0], "joint": 4, "joint_type": "revolute", "axis": [0.0, 0.0, 1.0]},
    {"name": "panda_link6", "parent": 5, "origin": [0.0, 0.0, 0.0], "rotation": [0.7071067811882787, 0.7071067811848163, 0.0, 0.0], "joint": 5, "joint_type": "revolute", "axis": [0.0, 0.0, 1.0]},
    {"name": "panda_link7", "parent": 6, "origin": [0.088, 0.0, 0.0], "rotation": [0.7071067811882787, 0.7071067811848163, 0.0, 0.0], "joint": 6, "joint_type": "revolute", "axis": [0.0, 0.0, 1.0]},
    {"name": "panda_link8", "parent": 7, "origin": [0.0, 0.0, 0.107], "rotation": [1.0, 0.0, 0.0, 0.0], "joint": null, "joint_type": "fixed"},
    {"name": "panda_hand", "parent": 8, "origin": [0.0, 0.0, 0.0], "rotation": [0.9238795325113726, 0.0, 0.0, -0.38268343236488267], "joint": null, "joint_type": "fixed"},
    {"name": "panda_leftfinger", "parent": 9, "origin": [0.0, 0.065, 0.0584], "rotation": [1.0, 0.0, 0.0, 0.0], "joint": null, "joint_type": "fixed"},
    {"name": "panda_rightfinger", "parent": 9, "origin": [0.0, -0.065, 0.0584], "rotation": [1.0, 0.0, 0.0, 0.0], "joint": null, "joint_type": "fixed"},
    {"name": "panda_grasptarget", "parent": 9, "origin": [0.0, 0.0, 0.105], "rotation": [1.0, 0.0, 0.0, 0.0], "joint": null, "joint_type": "fixed"},
  ],
  shapes: [],
};

// POST /v1/fk for the Panda: joints, end-effector position and every link's [name, origin, rotation].
const PANDA_FK = [
  {
    joints: [0, -0.785, 0, -2.356, 0, 1.571, 0.785],
    position: [0.3070195700516104, -4.4800552156942786e-12, 0.6972695582766444],
    links: [
      ["panda_link0", [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]],
      ["panda_link1", [0.0, 0.0, 0.333], [1.0, 0.0, 0.0, 0.0]],
      ["panda_link2", [0.0, 0.0, 0.333], [0.6533353406129887, -0.6533353406097896, -0.2704679883236496, -0.270467988324974]],
      ["panda_link3", [-0.22335675722929565, -1.0945688799779418e-12, 0.5565346930568351], [0.923955699470272, -5.551115123125783e-17, -0.3824994972760096, -1.8729739981182547e-12]],
      ["panda_link4", [-0.16499722502300168, -1.3801053016209767e-12, 0.6148477704980277], [0.4999490791049157, 0.4999490791073617, 0.5000509157062761, -0.5000509157107524]],
      ["panda_link5", [0.21901957005161027, -3.870724123913822e-12, 0.6972695582766444], [0.7070347681678407, 3.460620678907844e-12, 0.7071787868720663, -4.896638650109253e-12]],
      ["panda_link6", [0.21901957005161027, -3.870724123913822e-12, 0.6972695582766444], [0.7071067811872654, 0.7071067811858293, -2.4473483388656476e-12, -2.447348338877635e-12]],
      ["panda_link7", [0.3070195700516103, -4.479873009346125e-12, 0.6972695582766444], [3.200384401942191e-12, 0.923955699468948, -0.3824994972792074, 1.324940157572001e-12]],
      ["panda_link8", [0.3070195700516103, -5.221126712858664e-12, 0.5902695582766445], [3.200384401942191e-12, 0.923955699468948, -0.3824994972792074, 1.324940157572001e-12]],
      ["panda_hand", [0.3070195700516103, -5.221126712858664e-12, 0.5902695582766445], [3.4638022923007615e-12, 0.9999999801832391, 0.000199081693723846, -6.489944391054951e-16]],
      ["panda_leftfinger", [0.30704545067128153, -0.06499999485326793, 0.5318695582770949], [3.4638022923007615e-12, 0.9999999801832391, 0.000199081693723846, -6.489944391054951e-16]],
      ["panda_rightfinger", [0.30699368943193905, 0.06499999484201655, 0.5318695582761943], [3.4638022923007615e-12, 0.9999999801832391, 0.000199081693723846, -6.489944391054951e-16]],
      ["panda_grasptarget", [0.3070195700516103, -5.9485252069597534e-12, 0.48526955827664464], [3.4638022923007615e-12, 0.9999999801832391, 0.000199081693723846, -6.489944391054951e-16]],
    ],
  },
  {
    joints: [1.2, 0.6, -1.5, -1.0, 2.0, 3.0, -2.5],
    position: [0.4699000598281726, 0.11660618123733368, 0.8316955469644193],
    links: [
      ["panda_link0", [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]],
      ["panda_link1", [0.0, 0.0, 0.333], [0.8253356149096783, 0.0, 0.0, 0.5646424733950354]],
      ["panda_link2", [0.0, 0.0, 0.333], [0.43954462381841763, -0.6755249097740105, -0.2089643421073715, 0.5538957696848514]],
      ["panda_link3", [0.06465441488352955, 0.1663009581167741, 0.5938060543114583], [0.9446090901445757, -0.2883459683492304, 0.06472090142995099, -0.14276370081738465]],
      ["panda_link4", [0.14310032044028764, 0.14097050452931809, 0.5905109029592556], [0.6947652517889558, 0.43369742671519507, 0.17404747582483654, -0.5467314360142917]],
      ["panda_link5", [0.4646160759675769, 0.20116820688387654, 0.8079185973468929], [0.6528813970197955, 0.32912921024344605, 0.43071253462549397, 0.5290619594210948]],
      ["panda_link6", [0.4646160759675769, 0.20116820688387654, 0.8079185973468929], [-0.05317565638292193, 0.7260819410643755, -0.6446401872045615, 0.23327321635648995]],
      ["panda_link7", [0.46990005982817257, 0.11660618123733377, 0.8316955469644196], [0.415360866415311, 0.4260766150436416, 0.35982154528235, 0.718653271275026]],
      ["panda_link8", [0.5674106882200836, 0.13407101625956686, 0.8721388021284244], [0.415360866415311, 0.4260766150436416, 0.35982154528235, 0.718653271275026]],
      ["panda_hand", [0.5674106882200836, 0.13407101625956686, 0.8721388021284244], [0.6587601036190742, 0.25594571993306187, 0.4954842225382887, 0.5049973262734768]],
      ["panda_leftfinger", [0.5938702891668876, 0.16693425883864355, 0.9486597587672737], [0.6587601036190742, 0.25594571993306187, 0.4954842225382887, 0.5049973262734768]],
      ["panda_rightfinger", [0.6473925956487487, 0.12027219172345113, 0.8397652492573862], [0.6587601036190742, 0.25594571993306187, 0.4954842225382887, 0.5049973262734768]],
      ["panda_grasptarget", [0.6630986880439215, 0.1512094057673657, 0.911826108597775], [0.6587601036190742, 0.25594571993306187, 0.4954842225382887, 0.5049973262734768]],
    ],
  },
  {
    joints: [-0.5, 1.0, 0.8, -1.8, -2.2, 0.4, 1.5],
    position: [0.6074340562163193, 0.040711482994004566, 0.17683081848850807],
    links: [
      ["panda_link0", [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]],
      ["panda_link1", [0.0, 0.0, 0.333], [0.9689124217106447, 0.0, 0.0, -0.24740395925452294]],
      ["panda_link2", [0.0, 0.0, 0.333], [0.6851245437691541, -0.5173821608981266, 0.48199138953090925, 0.17494101728170175]],
      ["panda_link3", [0.23335344298250385, -0.12748156691591553, 0.5037355286543321], [0.8677282556978665, 0.2901418185259424, 0.38166290389346097, 0.13114429914261533]],
      ["panda_link4", [0.2889806520805144, -0.09043345973093407, 0.4553692039854435], [0.11511381785216838, 0.224893825778192, 0.866740985104484, -0.43003679006156487]],
      ["panda_link5", [0.548669568457056, 0.08870117458575373, 0.22141472230277914], [0.384256066872183, -0.78199088257335, 0.48511069224049663, -0.07419670422612878]],
      ["panda_link6", [0.548669568457056, 0.08870117458575373, 0.22141472230277914], [0.886794552245717, -0.2179095158618207, 0.3406421692655241, -0.22377170849386455]],
      ["panda_link7", [0.6074340562163194, 0.04071148299400476, 0.17683081848850785], [0.8435968071249803, 0.4023997412994241, -0.26193013658252867, 0.24044017709308277]],
      ["panda_link8", [0.5808530387802938, -0.04541103339603782, 0.23449676756343896], [0.8435968071249803, 0.4023997412994241, -0.26193013658252867, 0.24044017709308277]],
      ["panda_hand", [0.5808530387802938, -0.04541103339603782, 0.23449676756343896], [0.8713942960431145, 0.47200520858161377, -0.08800017795330212, -0.10069276327293444]],
      ["panda_leftfinger", [0.5723521209545875, -0.05769685334720716, 0.3205917907892215], [0.8713942960431145, 0.47200520858161377, -0.08800017795330212, -0.10069276327293444]],
      ["panda_rightfinger", [0.560338416077703, -0.12713558647624207, 0.21134924762692697], [0.8713942960431145, 0.47200520858161377, -0.08800017795330212, -0.10069276327293444]],
      ["panda_grasptarget", [0.5547688627916706, -0.12992378312458427, 0.29108484843136195], [0.8713942960431145, 0.47200520858161377, -0.08800017795330212, -0.10069276327293444]],
    ],
  },
];

test('tree FK of the Panda model matches POST /v1/fk link by link', () => {
  const panda = treeRobot(PANDA);
  assert.equal(panda.dof, 7);
  assert.equal(panda.joints[6].name, 'panda_joint7');
  for (const c of PANDA_FK) {
    const poses = linkPoses(panda, c.joints);
    assert.equal(poses.length, c.links.length);
    poses.forEach((p, k) => {
      const [name, origin, rotation] = c.links[k];
      assert.equal(PANDA.links[k].name, name);
      origin.forEach((v, i) => assert.ok(Math.abs(p.origin[i] - v) < 1e-9, `${name} origin ${p.origin} vs ${origin}`));
      const q = quaternion(p.R);
      const dot = Math.abs(q.reduce((s, v, i) => s + v * rotation[i], 0));
      assert.ok(dot > 1 - 1e-9, `${name} rotation ${q} vs ${rotation}`);
    });
    const e = endEffector(panda, c.joints);
    c.position.forEach((v, i) => assert.ok(Math.abs(e[i] - v) < 1e-9, `end effector ${e} vs ${c.position}`));
    assert.deepEqual(frames(panda, c.joints), poses);
  }
});

test('tree FK: a prismatic joint translates along its axis in the joint frame', () => {
  const robot = treeRobot({
    joint_names: ['slide'],
    limits: [[0, 1]],
    tip: 1,
    links: [
      { name: 'base', parent: null, origin: [0, 0, 0], rotation: [1, 0, 0, 0], joint: null, joint_type: 'fixed' },
      // The joint frame turned 90 degrees about z: its x axis is the base's y.
      { name: 'carriage', parent: 0, origin: [1, 0, 0], rotation: [Math.SQRT1_2, 0, 0, Math.SQRT1_2], joint: 0, joint_type: 'prismatic', axis: [1, 0, 0] },
    ],
    shapes: [{ link: 1, origin: [0, 0, 0], rotation: [1, 0, 0, 0], type: 'box', size: [0.2, 0.2, 0.2] }],
  });
  const p = endEffector(robot, [0.5]);
  [1, 0.5, 0].forEach((v, i) => assert.ok(Math.abs(p[i] - v) < 1e-12, `${p}`));
  assert.ok(robot.reach >= 2 - 1e-12);
});

test('URDF robots are the URDF presets and objects with a urdf document', () => {
  assert.ok(isUrdfRobot('panda') && isUrdfRobot('ur5') && isUrdfRobot({ urdf: '<robot/>' }));
  assert.ok(!isUrdfRobot('pi-5dof') && !isUrdfRobot({ convention: 'modified', joints: [] }) && !isUrdfRobot(null));
});
