// Small SVG line plots (no plotting library: four plots of a few series each), one style for all:
// axes with units, a legend, limits dashed, a cursor at the animation's time.

const SVG = 'http://www.w3.org/2000/svg';
export const COLOURS = ['#1f77b4', '#d62728', '#2ca02c', '#9467bd', '#ff7f0e', '#8c564b', '#e377c2'];

function el(name, attrs = {}, parent) {
  const e = document.createElementNS(SVG, name);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (parent) parent.appendChild(e);
  return e;
}

// Round tick steps (1, 2, 5 x 10^k) giving about `count` ticks over [lo, hi].
function ticks(lo, hi, count = 5) {
  const span = hi - lo;
  if (!(span > 0) || !Number.isFinite(span)) return [lo];
  const raw = span / count;
  const mag = 10 ** Math.floor(Math.log10(raw));
  const step = [1, 2, 5, 10].map((m) => m * mag).find((s) => s >= raw) ?? 10 * mag;
  const out = [];
  for (let v = Math.ceil(lo / step - 1e-9) * step; v <= hi + 1e-9 * span && out.length < 50; v += step) out.push(+v.toPrecision(12));
  return out;
}

// plot: {title, xLabel, yLabel, series: [{name, xs, ys, colour, step?}], lines: [{y, label, colour}],
// marker: {x, y, label}}. Returns {svg, setCursor(x)}.
export function linePlot(container, plot) {
  const W = 460, L = 58, R = 12, B = 40;
  // The legend runs in rows above the frame, one entry after another, so it never hides a curve.
  const entries = [];
  let lx = L, row = 0;
  for (const s of plot.series) {
    const width = 26 + 5.6 * s.name.length;
    if (lx + width > W - R && lx > L) [lx, row] = [L, row + 1];
    entries.push({ x: lx, row });
    lx += width;
  }
  const T = 30 + 13 * (row + 1), H = T + 164 + B;
  container.replaceChildren();
  const svg = el('svg', { viewBox: `0 0 ${W} ${H}`, class: 'plot', role: 'img', 'aria-label': plot.title }, container);
  el('text', { x: L, y: 16, class: 'plot-title' }, svg).textContent = plot.title;
  const xs = plot.series.flatMap((s) => s.xs);
  const ys = plot.series.flatMap((s) => s.ys).concat((plot.lines ?? []).map((l) => l.y));
  if (plot.marker) ys.push(plot.marker.y);
  const finite = ys.filter(Number.isFinite);
  let [x0, x1] = [Math.min(...xs), Math.max(...xs)];
  let [y0, y1] = [Math.min(...finite), Math.max(...finite)];
  if (!(x1 > x0)) x1 = x0 + 1;
  if (!(y1 > y0)) [y0, y1] = [y0 - 0.5, y1 + 0.5];
  const pad = 0.05 * (y1 - y0);
  y0 -= pad;
  y1 += pad;
  const px = (x) => L + ((x - x0) / (x1 - x0)) * (W - L - R);
  const py = (y) => T + ((y1 - y) / (y1 - y0)) * (H - T - B);
  const axes = el('g', { class: 'axes' }, svg);
  for (const t of ticks(x0, x1)) {
    el('line', { x1: px(t), x2: px(t), y1: T, y2: H - B, class: 'grid' }, axes);
    el('text', { x: px(t), y: H - B + 14, 'text-anchor': 'middle' }, axes).textContent = String(t);
  }
  for (const t of ticks(y0, y1)) {
    el('line', { x1: L, x2: W - R, y1: py(t), y2: py(t), class: 'grid' }, axes);
    el('text', { x: L - 5, y: py(t) + 4, 'text-anchor': 'end' }, axes).textContent = String(t);
  }
  el('rect', { x: L, y: T, width: W - L - R, height: H - T - B, class: 'frame' }, axes);
  el('text', { x: (L + W - R) / 2, y: H - 6, 'text-anchor': 'middle', class: 'label' }, axes).textContent = plot.xLabel;
  el('text', { x: 12, y: (T + H - B) / 2, 'text-anchor': 'middle', class: 'label', transform: `rotate(-90 12 ${(T + H - B) / 2})` }, axes).textContent = plot.yLabel;
  for (const line of plot.lines ?? []) {
    el('line', { x1: L, x2: W - R, y1: py(line.y), y2: py(line.y), stroke: line.colour ?? '#777', class: 'limit' }, svg);
  }
  const legend = el('g', { class: 'legend' }, svg);
  plot.series.forEach((s, k) => {
    const points = [];
    s.xs.forEach((x, i) => {
      if (!Number.isFinite(s.ys[i])) return;
      if (s.step && i > 0) points.push(`${px(x)},${py(s.ys[i - 1])}`);
      points.push(`${px(x)},${py(s.ys[i])}`);
    });
    el('polyline', { points: points.join(' '), fill: 'none', stroke: s.colour, 'stroke-width': 1.6, 'data-series': s.name, 'data-points': s.xs.length }, svg);
    const { x, row: r } = entries[k];
    const y = 36 + 13 * r;
    el('line', { x1: x, x2: x + 14, y1: y - 4, y2: y - 4, stroke: s.colour, 'stroke-width': 2 }, legend);
    el('text', { x: x + 18, y }, legend).textContent = s.name;
  });
  if (plot.marker && Number.isFinite(plot.marker.y)) {
    const m = el('g', { class: 'marker' }, svg);
    el('circle', { cx: px(plot.marker.x), cy: py(plot.marker.y), r: 4.5 }, m);
    el('text', { x: Math.min(px(plot.marker.x) + 7, W - R - 150), y: Math.max(py(plot.marker.y) - 7, T + 24) }, m).textContent = plot.marker.label;
  }
  const cursor = el('line', { y1: T, y2: H - B, class: 'cursor' }, svg);
  const setCursor = (x) => {
    cursor.setAttribute('x1', px(x));
    cursor.setAttribute('x2', px(x));
  };
  setCursor(x0);
  return { svg, setCursor, plot };
}
