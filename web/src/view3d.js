// The 3D view: world z up, the robot's units. Obstacles, the arm (a DH robot as capsules
// between its frame origins, a tree robot as its links' collision shapes), the roadmap,
// the planned path's end-effector trace, start/goal markers, and picking.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { ConvexGeometry } from 'three/addons/geometries/ConvexGeometry.js';
import { origins, linkPoses, quaternion } from './kinematics.js';

const SHEET_COLOURS = [0x1f77b4, 0xff7f0e, 0x2ca02c, 0x9467bd, 0x8c564b, 0xe377c2];
const UP = new THREE.Vector3(0, 0, 1);
const Y = new THREE.Vector3(0, 1, 0);

function quat(q) {
  // wire order [w, x, y, z]
  if (!q) return new THREE.Quaternion();
  return new THREE.Quaternion(q[1], q[2], q[3], q[0]).normalize();
}

function v3(p) {
  return new THREE.Vector3(p[0], p[1], p[2]);
}

function disposeGroup(g) {
  g.traverse((o) => {
    if (o.geometry) o.geometry.dispose();
    if (o.material) [].concat(o.material).forEach((m) => m.dispose());
  });
  g.clear();
}

/**
 * The mesh of a robot model's collision shape in its shape frame (`ball`: a shared unit
 * sphere), or null for an unknown type. Three's cylinders and capsules run along y; the
 * model's cylinders along the shape frame's z, its capsules from `a` to `b`.
 */
function shapeMesh(s, ball, mat) {
  switch (s.type) {
    case 'sphere': {
      const m = new THREE.Mesh(ball, mat);
      m.scale.setScalar(s.radius);
      return m;
    }
    case 'box':
      return new THREE.Mesh(new THREE.BoxGeometry(...s.size), mat);
    case 'cylinder': {
      const g = new THREE.CylinderGeometry(s.radius, s.radius, s.length, 24);
      g.rotateX(Math.PI / 2);
      return new THREE.Mesh(g, mat);
    }
    case 'capsule': {
      const a = v3(s.a), b = v3(s.b);
      const len = a.distanceTo(b);
      const m = new THREE.Mesh(new THREE.CapsuleGeometry(s.radius, len, 8, 16), mat);
      m.position.copy(a.clone().add(b).multiplyScalar(0.5));
      if (len > 0) m.quaternion.setFromUnitVectors(Y, b.clone().sub(a).normalize());
      return m;
    }
    case 'hull': {
      let g;
      try {
        g = new ConvexGeometry(s.points.map(v3));
      } catch {
        // Too few or coplanar points: their point cloud.
        return new THREE.Points(new THREE.BufferGeometry().setFromPoints(s.points.map(v3)), new THREE.PointsMaterial({ size: 3, sizeAttenuation: false }));
      }
      return new THREE.Mesh(g, mat);
    }
    default:
      return null;
  }
}

export class View3D {
  constructor(container) {
    this.container = container;
    this.webgl = true;
    try {
      this.renderer = new THREE.WebGLRenderer({ antialias: true });
    } catch (e) {
      this.webgl = false;
      this.renderer = null;
      const p = document.createElement('p');
      p.className = 'nowebgl';
      p.textContent = `WebGL is unavailable in this browser (${e.message}); the 3D view is off, the rest works.`;
      container.appendChild(p);
    }
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0xf4f5f7);
    this.camera = new THREE.PerspectiveCamera(45, 1, 0.01, 1e5);
    this.camera.up.copy(UP);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x8090a0, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.8);
    sun.position.set(1, -2, 3);
    this.scene.add(sun);

    this.groups = {};
    for (const name of ['helpers', 'obstacles', 'roadmap', 'path', 'markers', 'arm']) {
      this.groups[name] = new THREE.Group();
      this.groups[name].name = name;
      this.scene.add(this.groups[name]);
    }
    this.counts = { obstacles: 0, roadmapPoints: 0, roadmapEdges: 0, tracePoints: 0, waypoints: 0, links: 0, shapes: 0 };
    this.scale = 30;
    this.robot = null;
    this.pickHandler = null;
    this.pickZ = 0;
    this.frameCount = 0;
    // Rendered on demand (a change, a camera move, a resize): an idle page costs nothing,
    // which matters on machines that render WebGL in software.
    this.dirty = true;

    if (this.renderer) {
      this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
      container.appendChild(this.renderer.domElement);
      this.controls = new OrbitControls(this.camera, this.renderer.domElement);
      this.controls.enableDamping = false;
      this.controls.addEventListener('change', () => { this.dirty = true; });
      this.renderer.domElement.addEventListener('pointerdown', (e) => this._down(e));
      this.renderer.domElement.addEventListener('pointerup', (e) => this._up(e));
    }
    this.raycaster = new THREE.Raycaster();
    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();
    this.setExtent(30);
  }

  resize() {
    this.dirty = true;
    const w = Math.max(1, this.container.clientWidth);
    const h = Math.max(1, this.container.clientHeight);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    if (this.renderer) this.renderer.setSize(w, h, false);
  }

  /** Size the grid, axes and camera to a workspace of radius `r` (robot units). */
  setExtent(r) {
    this.dirty = true;
    this.scale = r;
    disposeGroup(this.groups.helpers);
    const grid = new THREE.GridHelper(2 * r, 20, 0x9aa4b0, 0xd0d5dc);
    grid.rotation.x = Math.PI / 2; // into the z = 0 plane
    this.groups.helpers.add(grid);
    const axes = new THREE.AxesHelper(r * 0.25);
    this.groups.helpers.add(axes);
    this.camera.near = r / 1000;
    this.camera.far = r * 100;
    // From the front right and above, across the arm: the paper's arm (docs/design.md)
    // turns from its start (yaw 1.11 rad) to its goal (1.57 rad) in planes nearly
    // perpendicular to this view, so its start pose is seen side-on, not edge-on.
    this.camera.position.set(r * 1.45, -r * 0.85, r * 1.1);
    this.camera.updateProjectionMatrix();
    if (this.controls) {
      this.controls.target.set(r * 0.1, r * 0.2, r * 0.3);
      this.controls.update();
    }
  }

  setObstacles(obstacles) {
    this.dirty = true;
    disposeGroup(this.groups.obstacles);
    this.counts.obstacles = 0;
    const r = this.scale;
    const solid = () => new THREE.MeshStandardMaterial({
      color: 0xc0392b, roughness: 0.7, metalness: 0, transparent: true, opacity: 0.8,
    });
    for (const ob of obstacles || []) {
      let obj = null;
      switch (ob.type) {
        case 'box': {
          obj = new THREE.Mesh(new THREE.BoxGeometry(...ob.size), solid());
          obj.position.copy(v3(ob.center));
          obj.quaternion.copy(quat(ob.rotation));
          obj.add(new THREE.LineSegments(new THREE.EdgesGeometry(obj.geometry), new THREE.LineBasicMaterial({ color: 0x7b241c })));
          break;
        }
        case 'sphere':
          obj = new THREE.Mesh(new THREE.SphereGeometry(ob.radius, 32, 16), solid());
          obj.position.copy(v3(ob.center));
          break;
        case 'cylinder': {
          const g = new THREE.CylinderGeometry(ob.radius, ob.radius, ob.height, 32);
          g.rotateX(Math.PI / 2); // three's axis is y; the service's is local z
          obj = new THREE.Mesh(g, solid());
          obj.position.copy(v3(ob.center));
          obj.quaternion.copy(quat(ob.rotation));
          break;
        }
        case 'capsule': {
          const a = v3(ob.a), b = v3(ob.b);
          const len = a.distanceTo(b);
          obj = new THREE.Mesh(new THREE.CapsuleGeometry(ob.radius, len, 8, 24), solid());
          obj.position.copy(a.clone().add(b).multiplyScalar(0.5));
          if (len > 0) obj.quaternion.setFromUnitVectors(Y, b.clone().sub(a).normalize());
          break;
        }
        case 'convex': {
          let g;
          try {
            g = new ConvexGeometry(ob.points.map(v3));
          } catch {
            g = new THREE.BufferGeometry().setFromPoints(ob.points.map(v3));
          }
          obj = new THREE.Mesh(g, solid());
          break;
        }
        case 'mesh': {
          const g = new THREE.BufferGeometry();
          g.setAttribute('position', new THREE.Float32BufferAttribute(ob.vertices.flat(), 3));
          g.setIndex(ob.triangles.flat());
          g.computeVertexNormals();
          const m = solid();
          m.side = THREE.DoubleSide;
          obj = new THREE.Mesh(g, m);
          break;
        }
        case 'halfspace': {
          // The plane normal . p = offset, drawn as a large square with a thin slab on the
          // solid side (normal . p <= offset).
          const n = v3(ob.normal).normalize();
          const size = 2.4 * r;
          const depth = r * 0.02;
          const slab = new THREE.Mesh(
            new THREE.BoxGeometry(size, size, depth),
            new THREE.MeshStandardMaterial({ color: 0x8d6e63, transparent: true, opacity: 0.35, depthWrite: false }),
          );
          slab.position.copy(n.clone().multiplyScalar(ob.offset - depth / 2));
          slab.quaternion.setFromUnitVectors(UP, n);
          obj = slab;
          break;
        }
        default:
          continue;
      }
      obj.userData.obstacle = ob.type;
      this.groups.obstacles.add(obj);
      this.counts.obstacles++;
    }
  }

  /** The robot to draw (from resolveRobot or treeRobot), or null. */
  setRobot(robot) {
    this.dirty = true;
    disposeGroup(this.groups.arm);
    this.robot = robot;
    this.links = [];
    this.joints = [];
    this.counts.links = 0;
    this.counts.shapes = 0;
    if (!robot) return;
    if (robot.kind === 'tree') {
      this._setTree(robot);
      return;
    }
    const linkMat = new THREE.MeshStandardMaterial({ color: 0x5d6d7e, roughness: 0.45, metalness: 0.2 });
    const jointMat = new THREE.MeshStandardMaterial({ color: 0x2e4053, roughness: 0.4, metalness: 0.2 });
    const cyl = new THREE.CylinderGeometry(1, 1, 1, 24, 1, true);
    const ball = new THREE.SphereGeometry(1, 24, 12);
    for (let i = 0; i < robot.dof; i++) {
      const m = new THREE.Mesh(cyl, linkMat);
      this.groups.arm.add(m);
      this.links.push(m);
    }
    for (let k = 0; k <= robot.dof; k++) {
      const rr = Math.max(robot.radius[k - 1] ?? 0, robot.radius[k] ?? 0) || this.scale * 0.01;
      const s = new THREE.Mesh(ball, jointMat);
      s.scale.setScalar(rr);
      this.groups.arm.add(s);
      this.joints.push(s);
    }
    const tool = new THREE.Mesh(new THREE.SphereGeometry(1, 16, 8), new THREE.MeshStandardMaterial({ color: 0xf1c40f }));
    tool.scale.setScalar(Math.max(...robot.radius, this.scale * 0.005) * 1.15);
    this.tool = tool;
    this.groups.arm.add(tool);
    this.counts.links = robot.dof;
  }

  /**
   * A tree robot: one group per link (posed by setPose) holding its collision shapes in
   * the link frame; links alternate two greys so neighbours stand apart.
   */
  _setTree(robot) {
    const mats = [0x5d6d7e, 0x85929e].map((color) => new THREE.MeshStandardMaterial({ color, roughness: 0.45, metalness: 0.2 }));
    const ball = new THREE.SphereGeometry(1, 20, 12);
    this.links = robot.model.links.map((l) => {
      const g = new THREE.Group();
      g.name = l.name;
      this.groups.arm.add(g);
      return g;
    });
    for (const s of robot.model.shapes) {
      const mesh = shapeMesh(s, ball, mats[s.link % 2]);
      if (!mesh) continue;
      // The shape frame in the link frame; the mesh inside it.
      const frame = new THREE.Group();
      frame.position.copy(v3(s.origin));
      frame.quaternion.copy(quat(s.rotation));
      frame.add(mesh);
      frame.userData.shape = s.type;
      this.links[s.link].add(frame);
      this.counts.shapes++;
    }
    const tool = new THREE.Mesh(new THREE.SphereGeometry(1, 16, 8), new THREE.MeshStandardMaterial({ color: 0xf1c40f }));
    tool.scale.setScalar(this.scale * 0.012);
    this.tool = tool;
    this.groups.arm.add(tool);
    this.counts.links = this.links.length;
  }

  /**
   * Pose the arm at joint vector `q`; returns the frame origins (DH) or the link origins
   * (tree).
   */
  setPose(q) {
    this.dirty = true;
    if (!this.robot) return null;
    if (this.robot.kind === 'tree') {
      const poses = linkPoses(this.robot, q);
      poses.forEach((p, k) => {
        this.links[k].position.copy(v3(p.origin));
        this.links[k].quaternion.copy(quat(quaternion(p.R)));
      });
      this.tool.position.copy(v3(poses[this.robot.tip].origin));
      this.pose = q.slice();
      return poses.map((p) => p.origin);
    }
    const o = origins(this.robot, q);
    for (let i = 0; i < this.robot.dof; i++) {
      const a = v3(o[i]), b = v3(o[i + 1]);
      const len = a.distanceTo(b);
      const m = this.links[i];
      m.visible = len > 1e-9;
      if (!m.visible) continue;
      const r = this.robot.radius[i] || this.scale * 0.01;
      m.position.copy(a.clone().add(b).multiplyScalar(0.5));
      m.quaternion.setFromUnitVectors(Y, b.clone().sub(a).normalize());
      m.scale.set(r, len, r);
    }
    o.forEach((p, k) => this.joints[k].position.copy(v3(p)));
    this.tool.position.copy(v3(o[o.length - 1]));
    this.pose = q.slice();
    return o;
  }

  setRoadmap(rm) {
    this.dirty = true;
    disposeGroup(this.groups.roadmap);
    this.counts.roadmapPoints = 0;
    this.counts.roadmapEdges = 0;
    this.roadmapPoints = null;
    if (!rm) return;
    const nodePos = new Float32Array(rm.nodes.length * 3);
    const nodeCol = new Float32Array(rm.nodes.length * 3);
    const c = new THREE.Color();
    rm.nodes.forEach((n, i) => {
      const p = rm.points[n.point];
      nodePos.set(p, 3 * i);
      c.setHex(SHEET_COLOURS[n.sheet % SHEET_COLOURS.length]);
      nodeCol.set([c.r, c.g, c.b], 3 * i);
    });
    const pg = new THREE.BufferGeometry();
    pg.setAttribute('position', new THREE.BufferAttribute(nodePos, 3));
    pg.setAttribute('color', new THREE.BufferAttribute(nodeCol, 3));
    const pts = new THREE.Points(pg, new THREE.PointsMaterial({ size: 3, sizeAttenuation: false, vertexColors: true }));
    pts.userData.roadmap = rm;
    this.groups.roadmap.add(pts);
    this.roadmapPoints = pts;

    const ePos = [];
    const eCol = [];
    for (const [i, j] of rm.edges) {
      const a = rm.nodes[i], b = rm.nodes[j];
      if (!a || !b || a.point === b.point) continue; // self-motion edges have no length
      ePos.push(...rm.points[a.point], ...rm.points[b.point]);
      c.setHex(a.sheet === b.sheet ? SHEET_COLOURS[a.sheet % SHEET_COLOURS.length] : 0x888888);
      eCol.push(c.r, c.g, c.b, c.r, c.g, c.b);
    }
    const eg = new THREE.BufferGeometry();
    eg.setAttribute('position', new THREE.Float32BufferAttribute(ePos, 3));
    eg.setAttribute('color', new THREE.Float32BufferAttribute(eCol, 3));
    this.groups.roadmap.add(new THREE.LineSegments(eg, new THREE.LineBasicMaterial({ vertexColors: true, transparent: true, opacity: 0.25 })));
    this.counts.roadmapPoints = rm.points.length;
    this.counts.roadmapEdges = rm.edges.length;
  }

  setRoadmapVisible(v) {
    this.dirty = true;
    this.groups.roadmap.visible = v;
  }

  /** The end-effector trace (dense points) and the waypoints' points. */
  setPath(trace, waypointPoints) {
    this.dirty = true;
    disposeGroup(this.groups.path);
    this.counts.tracePoints = 0;
    this.counts.waypoints = 0;
    if (!trace) return;
    const g = new THREE.BufferGeometry().setFromPoints(trace.map(v3));
    this.groups.path.add(new THREE.Line(g, new THREE.LineBasicMaterial({ color: 0x117a65 })));
    const wg = new THREE.SphereGeometry(this.scale * 0.012, 12, 8);
    const wm = new THREE.MeshBasicMaterial({ color: 0x0e6655 });
    for (const p of waypointPoints) {
      const s = new THREE.Mesh(wg, wm);
      s.position.copy(v3(p));
      this.groups.path.add(s);
    }
    this.counts.tracePoints = trace.length;
    this.counts.waypoints = waypointPoints.length;
  }

  /** Markers: `{ start, goal }` points or null. */
  setMarkers(m) {
    this.dirty = true;
    disposeGroup(this.groups.markers);
    const add = (p, colour) => {
      if (!p) return;
      const s = new THREE.Mesh(new THREE.OctahedronGeometry(this.scale * 0.03), new THREE.MeshBasicMaterial({ color: colour, wireframe: true }));
      s.position.copy(v3(p));
      this.groups.markers.add(s);
    };
    add(m.start, 0x2874a6);
    add(m.goal, 0xb9770e);
  }

  _down(e) {
    this.downAt = [e.clientX, e.clientY];
  }

  _up(e) {
    if (!this.pickHandler || !this.downAt) return;
    const moved = Math.hypot(e.clientX - this.downAt[0], e.clientY - this.downAt[1]);
    if (moved > 4) return; // a drag orbits, a click picks
    const p = this.pick(e.clientX, e.clientY);
    if (p) this.pickHandler(p);
  }

  /**
   * The point under the screen position: the nearest roadmap point when the roadmap is
   * shown (those are reachable and collision free), else the plane z = pickZ.
   */
  pick(clientX, clientY) {
    const rect = this.renderer.domElement.getBoundingClientRect();
    const ndc = new THREE.Vector2(((clientX - rect.left) / rect.width) * 2 - 1, -((clientY - rect.top) / rect.height) * 2 + 1);
    this.raycaster.setFromCamera(ndc, this.camera);
    if (this.roadmapPoints && this.groups.roadmap.visible) {
      this.raycaster.params.Points.threshold = this.scale * 0.02;
      const hit = this.raycaster.intersectObject(this.roadmapPoints)[0];
      if (hit) {
        const a = this.roadmapPoints.geometry.attributes.position;
        return [a.getX(hit.index), a.getY(hit.index), a.getZ(hit.index)];
      }
    }
    const plane = new THREE.Plane(UP, -this.pickZ);
    const out = new THREE.Vector3();
    if (!this.raycaster.ray.intersectPlane(plane, out)) return null;
    return [out.x, out.y, out.z];
  }

  /** Renders if anything changed since the last frame. */
  render() {
    if (!this.renderer || !this.dirty) return;
    this.dirty = false;
    this.renderer.render(this.scene, this.camera);
    this.frameCount++;
  }
}
