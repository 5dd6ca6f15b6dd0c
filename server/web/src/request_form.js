// The request editor: a form over the members people change most, on top of a request object
// that keeps every other member as loaded (an example, or JSON pasted in the JSON panel). Values
// are sent as typed: what is not a number is sent as text, so that the service's own validation
// (the one source of its rules) names the field, and its error appears next to that field.

// JSON Pointer (RFC 6901) helpers over plain objects.
const tokens = (pointer) => pointer.split('/').slice(1).map((t) => t.replace(/~1/g, '/').replace(/~0/g, '~'));
export function getAt(obj, pointer) {
  return tokens(pointer).reduce((o, t) => (o == null ? undefined : o[t]), obj);
}
function setAt(obj, pointer, value) {
  const ts = tokens(pointer);
  let o = obj;
  for (const t of ts.slice(0, -1)) {
    if (typeof o[t] !== 'object' || o[t] === null) o[t] = {};
    o = o[t];
  }
  o[ts[ts.length - 1]] = value;
}
function deleteAt(obj, pointer) {
  const ts = tokens(pointer);
  const parents = [obj];
  for (const t of ts.slice(0, -1)) {
    const next = parents[parents.length - 1]?.[t];
    if (typeof next !== 'object' || next === null) return;
    parents.push(next);
  }
  delete parents[parents.length - 1][ts[ts.length - 1]];
  // Objects the deletion left empty go too (an empty "direct": {} says nothing).
  for (let i = parents.length - 1; i > 0; --i) {
    if (Object.keys(parents[i]).length > 0) break;
    delete parents[i - 1][ts[i - 1]];
  }
}

const number = (text) => (text.trim() !== '' && Number.isFinite(Number(text)) ? Number(text) : text.trim());
const numberList = (text) => text.split(/[\s,;]+/).filter((t) => t !== '').map(number);
const show = (v) => (v === undefined || v === null ? '' : Array.isArray(v) ? v.join(', ') : String(v));

// Form members: pointer, label, kind, and the method they belong to (none: both).
const FIELDS = [
  { pointer: '/method', label: 'method', kind: 'select', options: ['direct', 'mpc'] },
  { pointer: '/arm/preset', label: 'arm preset', kind: 'preset' },
  { pointer: '/start', label: 'start (joint angles, rad or m)', kind: 'list' },
  { pointer: '/target', label: 'target position (m)', kind: 'list' },
  { pointer: '/target_orientation', label: 'target orientation (w, x, y, z; optional)', kind: 'list' },
  { pointer: '/dt', label: 'dt (s)', kind: 'number' },
  { pointer: '/direct/terminal_time', label: 'terminal time T (s)', kind: 'number', method: 'direct' },
  { pointer: '/mpc/horizon', label: 'horizon H (steps)', kind: 'number', method: 'mpc' },
  { pointer: '/mpc/max_steps', label: 'step limit', kind: 'number', method: 'mpc' },
  { pointer: '/mpc/stop_distance', label: 'stop distance ε (m²)', kind: 'number', method: 'mpc' },
  { pointer: '/weights/Q', label: 'Q (position error weight)', kind: 'weight' },
  { pointer: '/weights/R', label: 'R (velocity weight)', kind: 'weight' },
  { pointer: '/weights/Q_terminal', label: 'Q_K (terminal weight)', kind: 'weight', method: 'direct' },
  { pointer: '/collision/model', label: 'collision model', kind: 'select', options: ['', 'arm', 'end_effector'] },
  { pointer: '/collision/continuous', label: 'continuous (between steps)', kind: 'tristate' },
  { pointer: '/collision/self_collision', label: 'self-collision', kind: 'tristate' },
  { pointer: '/solver/obstacle_margin', label: 'obstacle margin (m)', kind: 'number' },
];

const OBSTACLE_FIELDS = {
  sphere: [['center', 'centre (m)'], ['radius', 'radius (m)']],
  box: [['center', 'centre (m)'], ['size', 'size (m, full sides)'], ['orientation', 'orientation (w, x, y, z)']],
  plane: [['point', 'point (m)'], ['normal', 'normal (solid opposite it)']],
};
const OBSTACLE_DEFAULTS = {
  sphere: { type: 'sphere', center: [0.5, 0, 0.5], radius: 0.1 },
  box: { type: 'box', center: [0.5, 0, 0.2], size: [0.2, 0.2, 0.2], orientation: [1, 0, 0, 0] },
  plane: { type: 'plane', point: [0, 0, 0], normal: [0, 0, 1] },
};

function fieldElement(pointer, label, control) {
  const wrap = document.createElement('label');
  wrap.className = 'field';
  wrap.dataset.pointer = pointer;
  const caption = document.createElement('span');
  caption.className = 'caption';
  caption.textContent = label;
  const error = document.createElement('span');
  error.className = 'field-error';
  error.setAttribute('role', 'alert');
  control.name = pointer;
  wrap.append(caption, control, error);
  return wrap;
}

export class RequestForm {
  // root: the form element; presets: GET /v1/presets' list; onChange(request) after every edit.
  constructor(root, presets, onChange) {
    this.root = root;
    this.presets = presets;
    this.onChange = onChange;
    this.request = {};
    root.addEventListener('input', () => this.onChange(this.read()));
    root.addEventListener('change', () => this.onChange(this.read()));
  }

  // Replaces the request and redraws the form from it.
  load(request) {
    this.request = structuredClone(request);
    this.render();
    this.onChange(this.read());
  }

  render() {
    const r = this.request;
    const fields = document.createElement('div');
    fields.className = 'fields';
    this.controls = {};
    for (const f of FIELDS) {
      let control;
      const value = getAt(r, f.pointer);
      if (f.kind === 'select' || f.kind === 'preset' || f.kind === 'tristate') {
        control = document.createElement('select');
        let options = f.options;
        if (f.kind === 'tristate') options = ['', 'true', 'false'];
        if (f.kind === 'preset') options = this.presets.map((p) => p.name);
        const custom = f.kind === 'preset' && (r.arm?.chain || r.arm?.urdf);
        if (custom) options = ['(custom arm: see JSON)'];
        for (const o of options) {
          const opt = document.createElement('option');
          opt.value = o;
          const preset = this.presets.find((p) => p.name === o);
          opt.textContent = o === '' ? '(default)' : preset ? `${o} (${preset.joints} joints)` : o;
          control.append(opt);
        }
        control.value = custom ? options[0] : value === undefined ? (f.kind === 'preset' ? 'puma560' : f.kind === 'select' && f.pointer === '/method' ? 'direct' : '') : String(value);
        control.disabled = Boolean(custom);
      } else {
        control = document.createElement('input');
        control.type = 'text';
        control.value = show(value);
        control.autocomplete = 'off';
        control.placeholder = '(default)';
      }
      this.controls[f.pointer] = control;
      const element = fieldElement(f.pointer, f.label, control);
      if (f.method) element.dataset.method = f.method;
      fields.append(element);
    }
    const obstacles = document.createElement('fieldset');
    obstacles.className = 'obstacles';
    obstacles.dataset.pointer = '/obstacles';
    const legend = document.createElement('legend');
    legend.textContent = 'obstacles';
    const obstacleError = document.createElement('span');
    obstacleError.className = 'field-error';
    obstacles.append(legend, obstacleError);
    this.obstacleRows = (r.obstacles ?? []).map((o, i) => this.obstacleRow(obstacles, o, i));
    const add = document.createElement('div');
    add.className = 'add-obstacle';
    for (const type of Object.keys(OBSTACLE_DEFAULTS)) {
      const b = document.createElement('button');
      b.type = 'button';
      b.textContent = `+ ${type}`;
      b.dataset.add = type;
      b.addEventListener('click', () => {
        this.request = this.read();
        this.request.obstacles = [...(this.request.obstacles ?? []), structuredClone(OBSTACLE_DEFAULTS[type])];
        this.render();
        this.onChange(this.read());
      });
      add.append(b);
    }
    obstacles.append(add);
    this.root.replaceChildren(fields, obstacles);
    this.showMethod();
    this.controls['/method'].addEventListener('change', () => this.showMethod());
  }

  obstacleRow(parent, obstacle, i) {
    const row = document.createElement('div');
    row.className = 'obstacle';
    row.dataset.pointer = `/obstacles/${i}`;
    const type = obstacle.type ?? 'sphere';
    const title = document.createElement('span');
    title.className = 'obstacle-title';
    title.textContent = `${i}: ${type}`;
    const remove = document.createElement('button');
    remove.type = 'button';
    remove.textContent = 'remove';
    remove.className = 'remove';
    remove.addEventListener('click', () => {
      this.request = this.read();
      this.request.obstacles.splice(i, 1);
      this.render();
      this.onChange(this.read());
    });
    const error = document.createElement('span');
    error.className = 'field-error';
    row.append(title, remove, error);
    const inputs = {};
    for (const [member, label] of OBSTACLE_FIELDS[type] ?? []) {
      const input = document.createElement('input');
      input.type = 'text';
      input.value = show(obstacle[member]);
      inputs[member] = input;
      row.append(fieldElement(`/obstacles/${i}/${member}`, label, input));
    }
    parent.append(row);
    return { obstacle, inputs };
  }

  showMethod() {
    const method = this.controls['/method'].value;
    for (const e of this.root.querySelectorAll('[data-method]')) e.hidden = e.dataset.method !== method;
  }

  // The request the form says: the loaded one with the form's members as typed.
  read() {
    const r = structuredClone(this.request);
    const method = this.controls['/method'].value;
    for (const f of FIELDS) {
      const control = this.controls[f.pointer];
      if (control.disabled) continue;
      const text = control.value;
      if ((f.method && f.method !== method) || text === '') {
        deleteAt(r, f.pointer);
        continue;
      }
      let value = text;
      if (f.kind === 'number') value = number(text);
      else if (f.kind === 'list') value = numberList(text);
      else if (f.kind === 'weight') {
        const list = numberList(text);
        value = list.length === 1 ? list[0] : list;
      } else if (f.kind === 'tristate') value = text === 'true';
      setAt(r, f.pointer, value);
    }
    // The other method's settings are not this plan's.
    deleteAt(r, method === 'direct' ? '/mpc' : '/direct');
    if (this.obstacleRows.length > 0 || r.obstacles) {
      r.obstacles = this.obstacleRows.map(({ obstacle, inputs }) => {
        const o = structuredClone(obstacle);
        for (const [member, input] of Object.entries(inputs)) {
          if (input.value.trim() === '') delete o[member];
          else o[member] = member === 'radius' ? number(input.value) : numberList(input.value);
        }
        return o;
      });
    }
    return r;
  }

  clearErrors() {
    for (const e of this.root.querySelectorAll('.field-error')) e.textContent = '';
    for (const e of this.root.querySelectorAll('.invalid')) e.classList.remove('invalid');
  }

  // Shows `message` next to the form member that `pointer` names, or its nearest enclosing one.
  // Returns whether the form has such a member.
  showError(pointer, message) {
    for (let p = pointer; p !== ''; p = p.slice(0, p.lastIndexOf('/'))) {
      const target = [...this.root.querySelectorAll('[data-pointer]')].find((e) => e.dataset.pointer === p && !e.hidden);
      if (!target) continue;
      target.classList.add('invalid');
      target.querySelector(':scope > .field-error').textContent = message;
      target.scrollIntoView({ block: 'nearest' });
      return true;
    }
    return false;
  }
}
