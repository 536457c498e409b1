// The run view's 3D scene with three.js (served from an installed package, see
// docs/design.md §13): the table, the scene's objects from their shapes, the arm (in MuJoCo,
// the JACO's own meshes as the model loads them; else a schematic arm), the end effector and
// the task's markers (a stream of liquid), moved by the run's frames.
// World frame: x forward, y left, z up, metres.

import * as THREE from "/vendor/three.module.min.js";

const MAX_MARKERS = 256;
const SCHEMATIC_LINKS_M = [0.42, 0.42];
const SHOULDER_M = [0, 0, 0.16];

/** Orbit, zoom and pan around a target with the mouse (drag, wheel, shift-drag or right-drag). */
class OrbitCamera {
  constructor(camera, element, onChange) {
    this.camera = camera;
    this.onChange = onChange;
    this.target = new THREE.Vector3(0.45, 0, 0.15);
    this.azimuth = (-150 * Math.PI) / 180;
    this.elevation = (28 * Math.PI) / 180;
    this.distance = 1.15;
    let drag = null;
    element.addEventListener("contextmenu", (e) => e.preventDefault());
    element.addEventListener("pointerdown", (e) => {
      drag = {x: e.clientX, y: e.clientY, pan: e.shiftKey || e.button === 2};
      element.setPointerCapture(e.pointerId);
    });
    element.addEventListener("pointerup", (e) => {
      drag = null;
      element.releasePointerCapture(e.pointerId);
    });
    element.addEventListener("pointermove", (e) => {
      if (!drag) return;
      const dx = e.clientX - drag.x;
      const dy = e.clientY - drag.y;
      drag.x = e.clientX;
      drag.y = e.clientY;
      if (drag.pan) this.pan(dx, dy);
      else {
        this.azimuth -= dx * 0.008;
        this.elevation = Math.min(1.5, Math.max(-0.2, this.elevation + dy * 0.008));
      }
      this.update();
    });
    element.addEventListener("wheel", (e) => {
      e.preventDefault();
      this.distance = Math.min(6, Math.max(0.3, this.distance * Math.exp(e.deltaY * 0.001)));
      this.update();
    }, {passive: false});
    this.update();
  }

  pan(dx, dy) {
    const k = this.distance * 0.0015;
    const right = new THREE.Vector3(-Math.sin(this.azimuth), Math.cos(this.azimuth), 0);
    this.target.addScaledVector(right, -dx * k);
    this.target.z += dy * k;
  }

  update() {
    const ce = Math.cos(this.elevation);
    this.camera.position.set(
      this.target.x + this.distance * ce * Math.cos(this.azimuth),
      this.target.y + this.distance * ce * Math.sin(this.azimuth),
      this.target.z + this.distance * Math.sin(this.elevation));
    this.camera.lookAt(this.target);
    this.onChange();
  }
}

const material = (colour, extra = {}) => new THREE.MeshStandardMaterial({color: colour, roughness: 0.6, metalness: 0.05, ...extra});

function cylinderMesh(shape, colour, opacity) {
  const group = new THREE.Group();
  const open = shape.opening_radius_m >= shape.radius_m;
  const body = new THREE.CylinderGeometry(shape.radius_m, shape.radius_m, shape.height_m, 40, 1, open);
  body.rotateX(Math.PI / 2);
  body.translate(0, 0, shape.bottom_z_m + shape.height_m / 2);
  const mat = material(colour, {transparent: opacity < 1, opacity, side: THREE.DoubleSide});
  group.add(new THREE.Mesh(body, mat));
  if (open) {
    const bottom = new THREE.CircleGeometry(shape.radius_m, 40);
    bottom.translate(0, 0, shape.bottom_z_m + 0.001);
    group.add(new THREE.Mesh(bottom, mat));
  } else if (shape.opening_radius_m > 0) {
    const neck = new THREE.CylinderGeometry(shape.opening_radius_m * 1.4, shape.opening_radius_m * 1.4, 0.025, 24);
    neck.rotateX(Math.PI / 2);
    neck.translate(0, 0, shape.bottom_z_m + shape.height_m + 0.0125);
    group.add(new THREE.Mesh(neck, material(0x2a5d8f)));
  }
  return group;
}

export class SceneView {
  constructor(canvas) {
    this.canvas = canvas;
    this.renderer = new THREE.WebGLRenderer({canvas, antialias: true});
    this.renderer.setPixelRatio(Math.min(2, window.devicePixelRatio || 1));
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0x20242c);
    this.camera = new THREE.PerspectiveCamera(45, 1, 0.01, 30);
    this.camera.up.set(0, 0, 1);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x404050, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.6);
    sun.position.set(1, -1, 2);
    this.scene.add(sun);
    this.content = new THREE.Group();
    this.scene.add(this.content);
    this.objects = new Map();
    this.pending = false;
    this.orbit = new OrbitCamera(this.camera, canvas, () => this.requestRender());
    new ResizeObserver(() => this.resize()).observe(canvas);
    this.resize();
  }

  resize() {
    const w = this.canvas.clientWidth || 640;
    const hgt = this.canvas.clientHeight || 460;
    this.renderer.setSize(w, hgt, false);
    this.camera.aspect = w / hgt;
    this.camera.updateProjectionMatrix();
    this.requestRender();
  }

  requestRender() {
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => {
      this.pending = false;
      this.renderer.render(this.scene, this.camera);
    });
  }

  /** Build the scene from a run's ``start`` message. */
  setScene(start) {
    this.content.clear();
    this.objects.clear();
    const sc = start.scene;
    const t = sc.table;
    const table = new THREE.Mesh(new THREE.BoxGeometry(t.size_m[0], t.size_m[1], 0.03), material(0xb8a58a));
    table.position.set(t.center_m[0], t.center_m[1], t.top_z_m - 0.015);
    this.content.add(table);
    const grid = new THREE.GridHelper(2, 20, 0x556070, 0x3a404c);
    grid.rotateX(Math.PI / 2);
    grid.position.z = t.top_z_m - 0.031;
    this.content.add(grid);
    const palette = [0xd9dde5, 0x6fa8dc, 0xe6a15c, 0x93c47d];
    sc.objects.forEach((o, i) => {
      let mesh = new THREE.Group();
      if (o.shape?.type === "cylinder") {
        const open = o.shape.opening_radius_m >= o.shape.radius_m;
        mesh = cylinderMesh(o.shape, open ? 0xf2f2f2 : palette[(i + 1) % palette.length], open ? 0.75 : 0.9);
      } else if (o.shape?.type === "cuboid") {
        mesh.add(new THREE.Mesh(new THREE.BoxGeometry(...o.shape.size_m), material(palette[i % palette.length])));
      }
      for (const p of Object.values(o.keypoints)) {
        const dot = new THREE.Mesh(new THREE.SphereGeometry(0.006, 10, 8), material(0xffd966));
        dot.position.set(p[0], p[1], p[2]);
        mesh.add(dot);
      }
      this.place(mesh, o.pose);
      this.content.add(mesh);
      this.objects.set(o.name, mesh);
    });
    const hand = new THREE.Group();
    const palm = new THREE.Mesh(new THREE.BoxGeometry(0.05, 0.09, 0.06), material(0x444a55));
    palm.position.set(-0.06, 0, 0);
    hand.add(palm);
    this.content.add(hand);
    this.objects.set("ee", hand);
    this.links = [];
    const linkMat = material(0x8a93a6, {metalness: 0.3});
    for (let k = 0; k < 8; k++) {
      const link = new THREE.Mesh(new THREE.CylinderGeometry(0.028, 0.028, 1, 16), linkMat);
      link.visible = false;
      this.content.add(link);
      this.links.push(link);
    }
    this.armBodies = start.arm_meshes ? this.buildArm(start.arm_meshes) : null;
    if (this.armBodies) {
      hand.visible = false; // the JACO's own hand is drawn
    } else {
      const base = new THREE.Mesh(new THREE.CylinderGeometry(0.06, 0.07, 0.16, 24), material(0x3d4350));
      base.rotateX(Math.PI / 2);
      base.position.set(0, 0, 0.08);
      this.content.add(base);
    }
    this.armKind = this.armBodies ? "meshes" : start.arm;
    this.canvas.dataset.arm = this.armKind;
    this.markers = new THREE.InstancedMesh(new THREE.SphereGeometry(1, 8, 6), material(0x4aa3ff, {transparent: true, opacity: 0.85, emissive: 0x103a66}), MAX_MARKERS);
    this.markers.count = 0;
    this.markers.frustumCulled = false; // its bounds change every frame
    this.content.add(this.markers);
    const goal = sc.objects.find((o) => o.name !== sc.grasped);
    if (goal) {
      this.orbit.target.set(goal.pose[0] * 0.75, goal.pose[1] * 0.6, 0.12);
      this.orbit.update();
    }
    this.requestRender();
  }

  /** The arm as MuJoCo draws it: a group per body, the compiled model's meshes in it. */
  buildArm(arm) {
    const geometries = arm.meshes.map((m) => {
      const g = new THREE.BufferGeometry();
      g.setAttribute("position", new THREE.Float32BufferAttribute(m.vertices, 3));
      g.setIndex(m.faces);
      g.computeVertexNormals();
      return g;
    });
    const bodies = arm.bodies.map(() => {
      const group = new THREE.Group();
      this.content.add(group);
      return group;
    });
    for (const geom of arm.geoms) {
      const [r, g, b, a] = geom.rgba;
      const mat = material(new THREE.Color(r, g, b), {metalness: 0.25, roughness: 0.45, transparent: a < 1, opacity: a});
      const mesh = new THREE.Mesh(geometries[geom.mesh], mat);
      mesh.position.set(...geom.pos);
      mesh.quaternion.set(geom.quat[1], geom.quat[2], geom.quat[3], geom.quat[0]);
      bodies[geom.body].add(mesh);
    }
    return bodies;
  }

  place(obj, pose) {
    obj.position.set(pose[0], pose[1], pose[2]);
    obj.quaternion.set(pose[4], pose[5], pose[6], pose[3]);
  }

  /** Move everything to a frame's state. */
  update(frame) {
    for (const [name, pose] of Object.entries(frame.poses)) {
      const obj = this.objects.get(name);
      if (obj) this.place(obj, pose);
    }
    if (this.armBodies && frame.arm_bodies) {
      frame.arm_bodies.forEach((pose, k) => { if (this.armBodies[k]) this.place(this.armBodies[k], pose); });
    }
    const points = this.armBodies ? [] : frame.arm || (frame.poses.ee ? this.schematicArm(frame.poses.ee) : []);
    this.links.forEach((link, k) => {
      const a = points[k];
      const b = points[k + 1];
      if (!a || !b) {
        link.visible = false;
        return;
      }
      const from = new THREE.Vector3(...a);
      const dir = new THREE.Vector3(...b).sub(from);
      const length = dir.length();
      link.visible = length > 1e-4;
      if (!link.visible) return;
      link.position.copy(from).addScaledVector(dir, 0.5);
      link.scale.set(1, length, 1);
      link.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), dir.normalize());
    });
    const m = new THREE.Matrix4();
    const n = Math.min(frame.markers.length, MAX_MARKERS);
    for (let i = 0; i < n; i++) {
      const [x, y, z, r] = frame.markers[i];
      const shown = Math.max(r * 1.6, 0.006); // drops drawn a little larger than they are, to be seen
      m.makeScale(shown, shown, shown).setPosition(x, y, z);
      this.markers.setMatrixAt(i, m);
    }
    this.markers.count = n;
    this.markers.instanceMatrix.needsUpdate = true;
    this.requestRender();
  }

  /** A two-link arm from the shoulder to the wrist behind the end effector (for an arm that
   * reports no links): elbow up, in the vertical plane through the base and the wrist. */
  schematicArm(ee) {
    const q = new THREE.Quaternion(ee[4], ee[5], ee[6], ee[3]);
    const wrist = new THREE.Vector3(-0.09, 0, 0).applyQuaternion(q).add(new THREE.Vector3(ee[0], ee[1], ee[2]));
    const s = new THREE.Vector3(...SHOULDER_M);
    const [l1, l2] = SCHEMATIC_LINKS_M;
    const d = wrist.clone().sub(s);
    const reach = Math.min(d.length(), l1 + l2 - 1e-3);
    const horiz = new THREE.Vector3(d.x, d.y, 0).normalize();
    const pitch = Math.atan2(d.z, Math.hypot(d.x, d.y));
    const bend = Math.acos(Math.min(1, (l1 * l1 + reach * reach - l2 * l2) / (2 * l1 * reach)));
    const a = pitch + bend;
    const elbow = s.clone().addScaledVector(horiz, l1 * Math.cos(a)).add(new THREE.Vector3(0, 0, l1 * Math.sin(a)));
    return [[0, 0, 0], s.toArray(), elbow.toArray(), wrist.toArray(), [ee[0], ee[1], ee[2]]];
  }
}
