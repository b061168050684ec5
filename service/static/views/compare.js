// Compare: several jobs' series overlaid (creep on and off, clearances, heads), one line per
// job on each chart; the jobs are picked from a list and kept in the URL (?ids=a,b).
import { api } from "../api.js";
import { Chart } from "../chart.js";
import { designText, h } from "../util.js";

const CHARTS = [
  ["Wear volume", "wear volume [mm³]", "wear_volume_mm3"],
  ["Creep volume", "creep volume [mm³]", "creep_volume_mm3"],
  ["Max linear penetration", "max linear penetration [mm]", "max_linear_penetration_mm"],
  ["Wear rate per million cycles (Mc)", "wear rate [mm³/Mc]", "wear_rate_mm3_per_mc"],
];

// Series of several jobs on one x axis: the union of their cycles, null where a job has none.
export function overlay(seriesList, name) {
  const xs = [...new Set(seriesList.flatMap((s) => s.cycles || []))].sort((a, b) => a - b);
  const lines = seriesList.map((s) => {
    const at = new Map((s.cycles || []).map((c, i) => [c, (s[name] || [])[i] ?? null]));
    return xs.map((x) => (at.has(x) ? at.get(x) : null));
  });
  return [xs.map((x) => x / 1e6), ...lines];
}

// A job id as the service makes them (32 hex digits). Anything else in ?ids= is refused here,
// before it becomes part of a fetched path: "../health" would send the user's token to routes
// the page never meant to call.
const JOB_ID = /^[0-9a-f]{32}$/;

export function parseIds(text) {
  const given = (text || "").split(",").filter(Boolean);
  return { ids: given.filter((id) => JOB_ID.test(id)), refused: given.filter((id) => !JOB_ID.test(id)) };
}

export async function compareView(root, _id, params) {
  const { ids, refused } = parseIds(params.get("ids"));
  const page = await api.jobs(null, 200);
  const picker = h(
    "div",
    { class: "picker" },
    page.items.map((j) =>
      h(
        "label",
        { class: "pick" },
        h("input", { type: "checkbox", value: j.id, checked: ids.includes(j.id) }),
        ` ${j.name || j.id.slice(0, 8)} (${j.status})`,
      ),
    ),
  );
  const apply = h("button", { id: "compare-apply" }, "Compare");
  apply.addEventListener("click", () => {
    const picked = [...picker.querySelectorAll("input:checked")].map((i) => i.value);
    history.replaceState(null, "", `/ui/compare?ids=${picked.join(",")}`);
    draw(picked);
  });
  const host = h("div", { class: "charts", id: "compare-charts" });
  root.append(h("h1", {}, "Compare jobs"));
  if (refused.length) {
    root.append(h("p", { class: "error", id: "compare-refused" }, `Not job ids, left out: ${refused.join(", ")}`));
  }
  root.append(h("details", { open: ids.length < 2 }, h("summary", {}, "Pick jobs"), picker, apply), host);
  let charts = [];

  async function draw(picked) {
    charts.forEach((c) => c.destroy());
    host.replaceChildren();
    charts = [];
    if (!picked.length) {
      host.append(h("p", { class: "muted" }, "Pick two or more jobs to overlay their series."));
      return;
    }
    const loaded = await Promise.all(picked.map((id) => Promise.all([api.series(id), api.spec(id).catch(() => null), api.job(id)])));
    const labels = loaded.map(([, spec, job]) => `${job.name ? `${job.name.slice(0, 40)}: ` : ""}${designText(spec)}`);
    for (const [title, yLabel, name] of CHARTS) {
      const cell = h("div", { class: "chart-cell" });
      host.append(cell);
      const chart = new Chart(cell, { title, xLabel: "cycles [million]", yLabel, points: true, series: labels.map((label) => ({ label })) });
      chart.setData(overlay(loaded.map(([s]) => s.series), name));
      charts.push(chart);
    }
  }
  await draw(ids);
  return () => charts.forEach((c) => c.destroy());
}
