// The viridis colour map (matplotlib's, sampled at 9 stops, linearly interpolated) and the
// colour bar that goes with a field: a gradient with its min, max and unit.
import { fmt, h, unitText } from "./util.js";

const STOPS = [
  [68, 1, 84], [71, 44, 122], [59, 81, 139], [44, 113, 142], [33, 144, 141],
  [39, 173, 129], [92, 200, 99], [170, 220, 50], [253, 231, 37],
];

// t in [0, 1] -> [r, g, b] in 0..255
export function viridis(t) {
  const x = Math.min(1, Math.max(0, Number.isFinite(t) ? t : 0)) * (STOPS.length - 1);
  const i = Math.min(STOPS.length - 2, Math.floor(x));
  const f = x - i;
  return STOPS[i].map((c, k) => Math.round(c + f * (STOPS[i + 1][k] - c)));
}

export function range(values) {
  let lo = Infinity;
  let hi = -Infinity;
  for (const v of values) {
    if (v < lo) lo = v;
    if (v > hi) hi = v;
  }
  return [lo, hi];
}

// A normaliser of values to [0, 1] over [lo, hi] (a constant field maps to 0).
export function normaliser(lo, hi) {
  const span = hi - lo;
  return (v) => (span > 0 ? (v - lo) / span : 0);
}

export function colourBar(label, unit, lo, hi) {
  const stops = STOPS.map((c, i) => `rgb(${c.join(",")}) ${(100 * i) / (STOPS.length - 1)}%`);
  return h(
    "div",
    { class: "colourbar" },
    h("div", { class: "cb-title" }, `${label} [${unitText(unit)}]`),
    h(
      "div",
      { class: "cb-row" },
      h("span", { class: "cb-min" }, `min ${fmt(lo)}`),
      h("div", { class: "cb-gradient", style: `background: linear-gradient(to right, ${stops.join(", ")})` }),
      h("span", { class: "cb-max" }, `max ${fmt(hi)} ${unitText(unit)}`),
    ),
  );
}
