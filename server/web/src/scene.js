// The 3D view: obstacles, the arm (its collision spheres, its links through the frame origins and
// its tool point), the tool's path along the motion, the target and the nearest approach. World
// coordinates are the arm's base frame (z up), in metres.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { armPose, jointsAt, sampleGrid } from './kinematics.js';

const v3 = (p) => new THREE.Vector3(p[0], p[1], p[2]);

function disposeAll(group) {
  group.traverse((o) => {
    o.geometry?.dispose();
    o.material?.dispose?.();
  });
  group.clear();
}

function obstacleMesh(obstacle) {
  const material = new THREE.MeshStandardMaterial({ color: 0xc0392b, transparent: true, opacity: 0.45, depthWrite: false });
  const type = obstacle.type ?? 'sphere';
  let mesh;
  if (type === 'sphere') {
    mesh = new THREE.Mesh(new THREE.SphereGeometry(obstacle.radius, 32, 16), material);
    mesh.position.copy(v3(obstacle.center));
  } else if (type === 'box') {
    mesh = new THREE.Mesh(new THREE.BoxGeometry(...obstacle.size), material);
    mesh.position.copy(v3(obstacle.center));
    const [w, x, y, z] = obstacle.orientation ?? [1, 0, 0, 0];
    mesh.quaternion.set(x, y, z, w).normalize();
  } else {
    // A half-space, drawn as a 2 m square of its boundary plane.
    material.color.set(0x8e6e53);
    material.opacity = 0.3;
    material.side = THREE.DoubleSide;
    mesh = new THREE.Mesh(new THREE.PlaneGeometry(2, 2), material);
    mesh.position.copy(v3(obstacle.point));
    mesh.quaternion.setFromUnitVectors(new THREE.Vector3(0, 0, 1), v3(obstacle.normal).normalize());
  }
  mesh.userData.obstacle = obstacle;
  return mesh;
}

export class PlanScene {
  constructor(canvas) {
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(window.devicePixelRatio);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0xf6f7f9);
    this.camera = new THREE.PerspectiveCamera(45, 1, 0.01, 50);
    this.camera.up.set(0, 0, 1);
    this.camera.position.set(2.0, -1.6, 1.5);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.target.set(0.3, 0, 0.5);
    this.controls.addEventListener('change', () => this.render());
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x667788, 2.2));
    const sun = new THREE.DirectionalLight(0xffffff, 1.5);
    sun.position.set(2, -3, 4);
    this.scene.add(sun);
    const grid = new THREE.GridHelper(2, 20, 0x9aa4b1, 0xd5dae0);
    grid.rotation.x = Math.PI / 2;
    this.scene.add(grid);
    this.scene.add(new THREE.AxesHelper(0.25));
    this.planGroup = new THREE.Group();
    this.armGroup = new THREE.Group();
    this.scene.add(this.planGroup, this.armGroup);
    new ResizeObserver(() => this.resize()).observe(canvas);
    this.resize();
  }

  resize() {
    const canvas = this.renderer.domElement;
    const w = canvas.clientWidth || 640, h = canvas.clientHeight || 480;
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.render();
  }

  render() {
    this.renderer.render(this.scene, this.camera);
  }

  // A new plan (the response) for the request that asked for it (for its target).
  show(plan, request) {
    this.plan = plan;
    disposeAll(this.planGroup);
    disposeAll(this.armGroup);
    for (const obstacle of plan.obstacles) this.planGroup.add(obstacleMesh(obstacle));
    // The tool's path as executed (8 samples a step) and its points at the steps.
    const path = sampleGrid(plan.steps, 8).map((s) => v3(armPose(plan.arm, jointsAt(plan, s)).tool));
    const pathLine = new THREE.Line(new THREE.BufferGeometry().setFromPoints(path), new THREE.LineBasicMaterial({ color: 0xe67e22 }));
    pathLine.name = 'tool-path';
    this.planGroup.add(pathLine);
    const stepPoints = new THREE.Points(
      new THREE.BufferGeometry().setFromPoints(plan.end_effector.map(v3)),
      new THREE.PointsMaterial({ color: 0xd35400, size: 5, sizeAttenuation: false }));
    stepPoints.name = 'tool-steps';
    this.planGroup.add(stepPoints);
    if (Array.isArray(request?.target) && request.target.length === 3) {
      const target = new THREE.Mesh(new THREE.SphereGeometry(0.015, 16, 8), new THREE.MeshStandardMaterial({ color: 0x27ae60 }));
      target.position.copy(v3(request.target));
      target.name = 'target';
      this.planGroup.add(target);
    }
    const near = plan.min_clearance_at;
    if (near && Number.isFinite(near.time)) {
      const pose = armPose(plan.arm, jointsAt(plan, near.time / plan.dt));
      const body = near.sphere >= 0 && near.body === 'collision_sphere' ? pose.spheres[near.sphere] : { center: pose.tool, radius: 0.01 };
      const marker = new THREE.Mesh(
        new THREE.SphereGeometry(Math.max(body.radius, 0.01) * 1.04, 24, 12),
        new THREE.MeshBasicMaterial({ color: 0xff00aa, wireframe: true }));
      marker.position.copy(v3(body.center));
      marker.name = 'nearest-approach';
      this.planGroup.add(marker);
    }
    // The arm, posed by setTime: its spheres, its links and its tool point.
    const sphereMaterial = new THREE.MeshStandardMaterial({ color: 0x2e86de, transparent: true, opacity: 0.35, depthWrite: false });
    this.sphereMeshes = plan.arm.collision_spheres.map((s) => {
      const m = new THREE.Mesh(new THREE.SphereGeometry(s.radius, 24, 12), sphereMaterial);
      this.armGroup.add(m);
      return m;
    });
    this.links = new THREE.Line(new THREE.BufferGeometry(), new THREE.LineBasicMaterial({ color: 0x1b2631, linewidth: 2 }));
    this.links.name = 'links';
    this.armGroup.add(this.links);
    this.tool = new THREE.Mesh(new THREE.SphereGeometry(0.012, 16, 8), new THREE.MeshStandardMaterial({ color: 0xf39c12 }));
    this.tool.name = 'tool';
    this.armGroup.add(this.tool);
    this.frame(path);
    this.setTime(0);
  }

  // Points the camera at the motion: the tool's path, the arm's spheres along it and the
  // obstacles that have a size (a plane has none).
  frame(path) {
    const box = new THREE.Box3().setFromPoints(path);
    for (const s of sampleGrid(this.plan.steps, 1)) {
      for (const sphere of armPose(this.plan.arm, jointsAt(this.plan, s)).spheres) {
        box.expandByPoint(v3(sphere.center).addScalar(sphere.radius));
        box.expandByPoint(v3(sphere.center).addScalar(-sphere.radius));
      }
    }
    for (const o of this.plan.obstacles) if ((o.type ?? 'sphere') !== 'plane') box.expandByPoint(v3(o.center));
    box.expandByPoint(new THREE.Vector3(0, 0, 0));
    const centre = box.getCenter(new THREE.Vector3());
    const radius = Math.max(box.getSize(new THREE.Vector3()).length() / 2, 0.3);
    const direction = new THREE.Vector3(1.0, -0.8, 0.6).normalize();
    const distance = radius / Math.sin((this.camera.fov * Math.PI) / 360);
    this.controls.target.copy(centre);
    this.camera.position.copy(centre).addScaledVector(direction, distance * 0.9);
    this.controls.update();
  }

  // Poses the arm at s steps into the motion (fractions interpolate, as executed).
  setTime(s) {
    if (!this.plan) return;
    const pose = armPose(this.plan.arm, jointsAt(this.plan, s));
    pose.spheres.forEach((sphere, k) => this.sphereMeshes[k].position.copy(v3(sphere.center)));
    // Frame origins where they move: consecutive equal origins (a rotation) are drawn once.
    const origins = [];
    for (const f of pose.frames) {
      const last = origins[origins.length - 1];
      if (!last || Math.hypot(f.p[0] - last.x, f.p[1] - last.y, f.p[2] - last.z) > 1e-9) origins.push(v3(f.p));
    }
    this.links.geometry.dispose();
    this.links.geometry = new THREE.BufferGeometry().setFromPoints(origins);
    this.tool.position.copy(v3(pose.tool));
    this.render();
  }

  // Where the drawn tool is, read off the scene graph (the end-to-end test compares it with the response).
  toolWorldPosition() {
    this.tool.updateWorldMatrix(true, false);
    const p = new THREE.Vector3();
    this.tool.getWorldPosition(p);
    return [p.x, p.y, p.z];
  }
}
