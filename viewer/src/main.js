// The replay of a `dangerfield sim` run: the robot's links as capsules
// coloured by their share of the danger field, every person's primitives,
// S_p about the link point nearest a person, the target waypoint, the cell's
// fixed obstacles, the floor and a heat-coloured slice of the field; below,
// DF over time with the thresholds and the suspensions, its cursor following
// the 3-D view. Everything is in the page: no network at view time.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';

import { frameAt, loadReplay } from './data.js';
import { DfPlot } from './plot.js';

const stateColours = {
  STARTING: '#888888',
  RUNNING: '#2ca02c',
  SUSPENDED: '#e69500',
  PROTECTIVE_STOP: '#d62728',
  DONE: '#1f77b4',
};
const linkColour = new THREE.Color('#6c8ebf');
const hotColour = new THREE.Color('#d62728');

// A capsule between two points: a unit cylinder scaled to the length, and a
// sphere at each end.
class CapsuleMesh extends THREE.Group {
  constructor(radius, material, name) {
    super();
    this.name = name;
    this.cylinder = new THREE.Mesh(new THREE.CylinderGeometry(radius, radius, 1, 20), material);
    this.endA = new THREE.Mesh(new THREE.SphereGeometry(radius, 20, 12), material);
    this.endB = new THREE.Mesh(new THREE.SphereGeometry(radius, 20, 12), material);
    this.add(this.cylinder, this.endA, this.endB);
  }
  setEnds(a, b) {
    const axis = new THREE.Vector3().subVectors(b, a);
    const length = axis.length();
    this.endA.position.copy(a);
    this.endB.position.copy(b);
    this.cylinder.position.addVectors(a, b).multiplyScalar(0.5);
    this.cylinder.scale.set(1, Math.max(length, 1e-6), 1);
    if (length > 1e-9)
      this.cylinder.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), axis.divideScalar(length));
  }
}

// The heat colour map of the field slice: transparent where the field is low.
function heat(v) {
  const x = v / 255;
  const r = Math.min(1, 3 * x);
  const g = Math.min(1, Math.max(0, 3 * x - 1));
  const b = Math.min(1, Math.max(0, 3 * x - 2));
  return [r * 255, g * 255, b * 255, x < 0.02 ? 0 : 70 + 180 * x];
}

function main() {
  const replay = loadReplay(window.DANGERFIELD_REPLAY);
  const { arrays } = replay;
  const L = replay.links.length;
  const n = replay.frames;
  document.getElementById('title').textContent =
    `${replay.scenario} — ${replay.robot}, ${replay.duration_s.toFixed(1)} s`;
  document.title = `dangerfield replay: ${replay.scenario}`;

  // Scene, z up as in the robot's base frame.
  const view = document.getElementById('view');
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  view.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color('#f4f5f7');
  const camera = new THREE.PerspectiveCamera(45, 1, 0.05, 100);
  camera.up.set(0, 0, 1);
  camera.position.set(3.0, 1.9, 1.9);
  const controls = new OrbitControls(camera, renderer.domElement);
  controls.target.set(0.2, -0.4, 0.75);
  controls.update();
  scene.add(new THREE.HemisphereLight('#ffffff', '#8899aa', 2.2));
  const sun = new THREE.DirectionalLight('#ffffff', 1.5);
  sun.position.set(3, -2, 5);
  scene.add(sun);

  // The floor.
  const floor = new THREE.Mesh(
    new THREE.PlaneGeometry(8, 8),
    new THREE.MeshStandardMaterial({ color: '#d9dce1', roughness: 1 }),
  );
  floor.name = 'floor';
  scene.add(floor);
  const grid = new THREE.GridHelper(8, 16, '#b0b4bb', '#c4c7cc');
  grid.rotation.x = Math.PI / 2;
  grid.position.z = 0.001;
  scene.add(grid);

  // The robot: one capsule per link of the wire model.
  const robot = new THREE.Group();
  robot.name = 'robot';
  const linkMaterials = [];
  const links = replay.links.map((link, i) => {
    const material = new THREE.MeshStandardMaterial({ color: linkColour, roughness: 0.5 });
    linkMaterials.push(material);
    const mesh = new CapsuleMesh(Math.max(link.radius, 0.01), material, `robot-link-${i}`);
    robot.add(mesh);
    return mesh;
  });
  scene.add(robot);

  // Everyone: per person four arm capsules, the torso triangle, the head
  // sphere, four leg capsules (radius 0: a body without legs, not drawn).
  const P = replay.people;
  const skin = new THREE.MeshStandardMaterial({ color: '#e0a040', roughness: 0.7 });
  const torsoMaterial = new THREE.MeshStandardMaterial({
    color: '#e0a040',
    side: THREE.DoubleSide,
    roughness: 0.7,
  });
  const people = replay.person_radii.map((radii, n) => {
    const group = new THREE.Group();
    group.name = n === 0 ? 'person' : `person-${n}`;
    const arms = radii.slice(0, 4).map((r, i) => {
      const m = new CapsuleMesh(r, skin, `person-${n}-arm-${i}`);
      group.add(m);
      return m;
    });
    const legs = radii.slice(6, 10).map((r, i) => {
      const m = new CapsuleMesh(Math.max(r, 1e-3), skin, `person-${n}-leg-${i}`);
      m.visible = r > 0;
      if (r > 0) group.add(m);
      return m;
    });
    const torsoGeometry = new THREE.BufferGeometry();
    torsoGeometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(9), 3));
    const torso = new THREE.Mesh(torsoGeometry, torsoMaterial);
    torso.name = `person-${n}-torso`;
    group.add(torso);
    const head = new THREE.Mesh(new THREE.SphereGeometry(radii[5], 24, 16), skin);
    head.name = `person-${n}-head`;
    group.add(head);
    scene.add(group);
    return { group, arms, legs, torsoGeometry, head };
  });

  // S_p about the link point nearest a person: amber, red while S < S_p.
  const spMaterial = new THREE.MeshStandardMaterial({
    color: '#f0b020',
    transparent: true,
    opacity: 0.18,
    depthWrite: false,
  });
  const spShell = new THREE.Mesh(new THREE.SphereGeometry(1, 32, 16), spMaterial);
  spShell.name = 'ssm-protective-separation';
  spShell.visible = false;
  scene.add(spShell);

  // The cell's fixed obstacles (the machine, tables), drawn once.
  const cell = new THREE.Mesh(
    new THREE.BufferGeometry(),
    new THREE.MeshStandardMaterial({
      color: '#8a929c',
      roughness: 0.8,
      side: THREE.DoubleSide,
      transparent: true,
      opacity: 0.85,
    }),
  );
  cell.name = 'cell';
  const cellPositions = Float32Array.from(replay.arrays.cell_mm, (v) => v / 1000);
  cell.geometry.setAttribute('position', new THREE.BufferAttribute(cellPositions, 3));
  cell.geometry.computeVertexNormals();
  cell.visible = replay.cell.triangles > 0;
  scene.add(cell);

  // The target waypoint.
  const target = new THREE.Mesh(
    new THREE.SphereGeometry(0.03, 16, 12),
    new THREE.MeshStandardMaterial({ color: '#2ca02c', emissive: '#145214' }),
  );
  target.name = 'target';
  scene.add(target);

  // The field slice: a heat-coloured texture on a horizontal plane.
  const s = replay.slice;
  document.getElementById('slice-z').textContent = s.z.toFixed(2);
  const texels = new Uint8Array(s.nx * s.ny * 4);
  const texture = new THREE.DataTexture(texels, s.nx, s.ny, THREE.RGBAFormat);
  texture.magFilter = THREE.LinearFilter;
  texture.needsUpdate = true;
  const slice = new THREE.Mesh(
    new THREE.PlaneGeometry(s.x1 - s.x0, s.y1 - s.y0),
    new THREE.MeshBasicMaterial({ map: texture, transparent: true, depthWrite: false, side: THREE.DoubleSide }),
  );
  slice.name = 'field-slice';
  slice.position.set((s.x0 + s.x1) / 2, (s.y0 + s.y1) / 2, s.z);
  scene.add(slice);
  let shownSlice = -1;
  const showSlice = (t) => {
    const k = Math.min(s.count - 1, Math.max(0, Math.round(t / s.dt)));
    if (k === shownSlice) return;
    shownSlice = k;
    const cells = s.nx * s.ny;
    for (let c = 0; c < cells; ++c) texels.set(heat(arrays.slices[k * cells + c]), 4 * c);
    texture.needsUpdate = true;
  };

  // One frame of the run into the scene.
  const a = new THREE.Vector3();
  const b = new THREE.Vector3();
  const point = (array, index) =>
    new THREE.Vector3(array[index] / 1000, array[index + 1] / 1000, array[index + 2] / 1000);
  const stateLabel = document.getElementById('state');
  let frame = -1;
  const showFrame = (i) => {
    frame = i;
    for (let l = 0; l < L; ++l) {
      const o = (i * L + l) * 6;
      a.copy(point(arrays.links_mm, o));
      b.copy(point(arrays.links_mm, o + 3));
      links[l].setEnds(a, b);
      // Redder: a larger share of a larger field (full red at DF_sup).
      const share = arrays.share[i * L + l] / 255;
      const level = Number.isFinite(arrays.df[i]) ? Math.min(1, arrays.df[i] / replay.df_sup) : 0;
      linkMaterials[l].color.copy(linkColour).lerp(hotColour, Math.min(1, 2 * share * level));
    }
    for (let n = 0; n < P; ++n) {
      const { group, arms, legs, torsoGeometry, head } = people[n];
      group.visible = arrays.person_valid[i * P + n] === 1;
      if (!group.visible) continue;
      const p = (k) => point(arrays.person_mm, ((i * P + n) * 20 + k) * 3);
      for (let k = 0; k < 4; ++k) arms[k].setEnds(p(2 * k), p(2 * k + 1));
      for (let k = 0; k < 4; ++k) if (legs[k].visible) legs[k].setEnds(p(12 + 2 * k), p(13 + 2 * k));
      const pos = torsoGeometry.attributes.position;
      for (let k = 0; k < 3; ++k) pos.setXYZ(k, ...p(8 + k).toArray());
      pos.needsUpdate = true;
      torsoGeometry.computeVertexNormals();
      torsoGeometry.computeBoundingSphere();
      head.position.copy(p(11));
    }
    const spLink = arrays.ssm_link[i];
    spShell.visible = spLink !== 255 && spLink < L && arrays.ssm_mm[i] !== 0;
    if (spShell.visible) {
      const o = (i * L + spLink) * 6;
      const s = arrays.ssm_s[i] / 255;
      a.copy(point(arrays.links_mm, o));
      b.copy(point(arrays.links_mm, o + 3));
      spShell.position.copy(a).lerp(b, s);
      spShell.scale.setScalar(Math.abs(arrays.ssm_mm[i]) / 1000);
      spMaterial.color.set(arrays.ssm_mm[i] < 0 ? '#e02020' : '#f0b020');
    }
    const w = replay.waypoints[arrays.waypoint[i]];
    if (w) target.position.set(...w.position);
    const state = replay.states[arrays.state[i]];
    stateLabel.textContent = state;
    stateLabel.style.background = stateColours[state] || '#888';
  };

  // Playback and the controls.
  const slider = document.getElementById('slider');
  const play = document.getElementById('play');
  const speed = document.getElementById('speed');
  const timeLabel = document.getElementById('time');
  slider.max = String(n - 1);
  let t = 0;
  let playing = false;
  const plot = new DfPlot(document.getElementById('plot-canvas'), replay, (time) => seek(time));
  const seek = (time) => {
    t = Math.min(replay.duration_s, Math.max(0, time));
    const i = frameAt(replay, t);
    if (i !== frame) showFrame(i);
    showSlice(t);
    slider.value = String(i);
    timeLabel.textContent = `t = ${t.toFixed(2)} s`;
    plot.setTime(t);
  };
  slider.addEventListener('input', () => seek(arrays.t[Number(slider.value)]));
  play.addEventListener('click', () => {
    playing = !playing;
    if (playing && t >= replay.duration_s) seek(0);
    play.textContent = playing ? 'Pause' : 'Play';
  });
  window.addEventListener('keydown', (e) => {
    if (e.code === 'Space' && e.target === document.body) {
      e.preventDefault();
      play.click();
    }
  });

  const resize = () => {
    const w = view.clientWidth;
    const h = view.clientHeight;
    renderer.setSize(w, h);
    camera.aspect = w / Math.max(h, 1);
    camera.updateProjectionMatrix();
  };
  new ResizeObserver(resize).observe(view);
  resize();

  let last = performance.now();
  const tick = (now) => {
    const dt = (now - last) / 1000;
    last = now;
    if (playing) {
      seek(t + dt * Number(speed.value));
      if (t >= replay.duration_s) play.click();
    }
    controls.update();
    renderer.render(scene, camera);
    requestAnimationFrame(tick);
  };
  seek(0);
  requestAnimationFrame(tick);

  // For tests and the console: what is on the screen.
  window.dangerfieldViewer = {
    frame: () => frame,
    frames: () => n,
    arrays: () => arrays,
    time: () => t,
    seek,
    state: () => stateLabel.textContent,
    cursorX: () => plot.cursorX(),
    linkEnds: () =>
      links.map((l) => [...l.endA.position.toArray(), ...l.endB.position.toArray()]),
    scene: () => ({
      robotLinks: robot.children.length,
      people: people.length,
      personParts: people[0].group.children.length,
      personVisible: people[0].group.visible,
      peopleVisible: people.filter((p) => p.group.visible).length,
      protectiveSeparation: spShell.visible ? spShell.scale.x : 0,
      cellTriangles: cell.geometry.getAttribute('position').count / 3,
      target: target.visible,
      slice: slice.visible,
      plotWidth: document.getElementById('plot-canvas').width,
    }),
    render: () => renderer.render(scene, camera),
  };
}

try {
  main();
} catch (e) {
  document.body.textContent = `This replay cannot be shown: ${e.message}`;
  throw e;
}
