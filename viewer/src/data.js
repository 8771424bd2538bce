// The run's data as `dangerfield sim` embeds it (window.DANGERFIELD_REPLAY):
// a JSON header and typed arrays in base64 (little-endian). Positions are
// integers in millimetres; the field slices are log-scaled bytes.

function bytes(b64) {
  const s = atob(b64);
  const out = new Uint8Array(s.length);
  for (let i = 0; i < s.length; ++i) out[i] = s.charCodeAt(i);
  return out;
}

const kinds = {
  f32: (b) => new Float32Array(b.buffer, b.byteOffset, b.byteLength / 4),
  i16: (b) => new Int16Array(b.buffer, b.byteOffset, b.byteLength / 2),
  u8: (b) => b,
};

/** Decodes the embedded run; throws with a clear message if it is not there. */
export function loadReplay(raw) {
  if (!raw || raw.version !== 2) throw new Error('no replay data of version 2 in this page');
  const arrays = {};
  for (const [name, { type, data }] of Object.entries(raw.arrays)) {
    if (!kinds[type]) throw new Error(`array ${name}: unknown type ${type}`);
    // Copy into an aligned buffer: the views need 2- or 4-byte alignment.
    const b = bytes(data);
    const aligned = new Uint8Array(new ArrayBuffer(b.byteLength));
    aligned.set(b);
    arrays[name] = kinds[type](aligned);
  }
  const n = raw.frames;
  const L = raw.links.length;
  const check = (name, per) => {
    if (arrays[name].length !== n * per)
      throw new Error(`array ${name}: ${arrays[name].length} values, expected ${n * per}`);
  };
  check('t', 1);
  check('links_mm', L * 6);
  const P = raw.people;
  if (!Number.isInteger(P) || P < 1 || raw.person_radii.length !== P)
    throw new Error(`people: ${P}, with ${raw.person_radii.length} sets of radii; expected >= 1 of each, equal`);
  // A person: 4 arm capsules, the torso, the head, 4 leg capsules (20 points, 10 radii).
  if (raw.person_radii.some((r) => r.length !== 10))
    throw new Error('person_radii: expected 10 radii a person (arms, torso, head, legs)');
  check('person_mm', P * 20 * 3);
  check('person_valid', P);
  check('df', 1);
  check('ssm_link', 1);
  check('ssm_s', 1);
  check('ssm_mm', 1);
  check('state', 1);
  check('waypoint', 1);
  check('share', L);
  if (arrays.cell_mm.length !== raw.cell.triangles * 9)
    throw new Error(`array cell_mm: ${arrays.cell_mm.length} values, expected ${raw.cell.triangles * 9}`);
  return { ...raw, arrays };
}

/** Index of the last frame at or before time t (s). */
export function frameAt(replay, t) {
  const times = replay.arrays.t;
  let lo = 0;
  let hi = times.length - 1;
  if (t <= times[0]) return 0;
  if (t >= times[hi]) return hi;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (times[mid] <= t) lo = mid;
    else hi = mid;
  }
  return lo;
}
