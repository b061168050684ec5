// The job list: status, progress, design, headline results; a status filter; polling that
// slows down while nothing is queued or running.
import { api } from "../api.js";
import { navigate } from "../nav.js";
import { FINAL, designText, failureBox, fmt, fmtCyclesOf, fmtDuration, fmtTime, h, poller, statusBadge } from "../util.js";

const STATUSES = ["", "queued", "running", "succeeded", "failed", "cancelled"];
//: polling interval while a listed job is active, and the longest back-off [ms]
export const FAST_MS = 2000;
export const SLOW_MS = 30000;

// Specs never change and a series only changes with updates_done: cached across visits.
const specs = new Map();
const headlines = new Map(); // id -> {updates, values}

async function specOf(id) {
  if (!specs.has(id)) specs.set(id, api.spec(id).catch(() => null));
  return specs.get(id);
}

async function headlineOf(job) {
  const key = `${job.progress.updates_done}:${job.status}`;
  const cached = headlines.get(job.id);
  if (cached && cached.key === key) return cached.values;
  if (job.progress.updates_done === 0) return null;
  const { series } = await api.series(job.id);
  const last = (name) => (series[name] && series[name].length ? series[name][series[name].length - 1] : null);
  const values = {
    wear: last("wear_volume_mm3"),
    creep: last("creep_volume_mm3"),
    pen: last("max_linear_penetration_mm"),
  };
  headlines.set(job.id, { key, values });
  return values;
}

function progressCell(job) {
  const p = job.progress;
  const pct = Math.round(100 * (p.fraction || 0));
  const parts = [`${fmtCyclesOf(p.cycles_done, p.cycles_total)}`];
  if (job.status === "running") {
    if (p.phase === "initial") parts.push("initial creep phase");
    else if (p.phase === "steady") parts.push("steady phase");
    else if (p.phase) parts.push(`set-up: ${p.phase}`);
    if (p.eta_s !== null && p.eta_s !== undefined) parts.push(`ETA ${fmtDuration(p.eta_s)}`);
  }
  return h(
    "td",
    { class: "progress-cell" },
    h("progress", { max: 100, value: pct }),
    h("div", { class: "small" }, parts.join(", ")),
  );
}

export async function listView(root, _id, params) {
  let status = params.get("status") || "";
  const selected = new Set();
  const filter = h(
    "select",
    { id: "status-filter", "aria-label": "status filter" },
    STATUSES.map((s) => h("option", { value: s, selected: s === status }, s || "all statuses")),
  );
  const compare = h("button", { id: "compare-selected", disabled: true }, "Compare selected");
  const tbody = h("tbody");
  const info = h("span", { class: "muted small", id: "list-info" });
  const banner = h("div", { id: "banner" });
  root.append(
    banner,
    h("div", { class: "toolbar" }, h("h1", {}, "Jobs"), filter, h("a", { class: "button", href: "/ui/submit" }, "Submit a job"), compare, info),
    h(
      "table",
      { class: "jobs", id: "jobs" },
      h(
        "thead",
        {},
        h(
          "tr",
          {},
          ["", "job", "status", "progress", "design", "wear volume [mm³]", "creep volume [mm³]", "max penetration [mm]", "created"].map((t) => h("th", {}, t)),
        ),
      ),
      tbody,
    ),
  );
  compare.addEventListener("click", () => navigate(`/ui/compare?ids=${[...selected].join(",")}`));

  let interval = FAST_MS;
  const refresh = async () => {
    const page = await api.jobs(status);
    banner.replaceChildren();
    const rows = await Promise.all(
      page.items.map(async (job) => {
        const [spec, head] = await Promise.all([specOf(job.id), headlineOf(job).catch(() => null)]);
        const box = h("input", {
          type: "checkbox",
          "aria-label": `select ${job.id}`,
          checked: selected.has(job.id),
          onchange: (e) => {
            if (e.target.checked) selected.add(job.id);
            else selected.delete(job.id);
            compare.disabled = selected.size < 1;
          },
        });
        return h(
          "tr",
          { dataset: { job: job.id, status: job.status } },
          h("td", {}, box),
          h("td", {}, h("a", { href: `/ui/jobs/${job.id}` }, job.name || job.id.slice(0, 8)), h("div", { class: "small muted mono" }, job.id.slice(0, 8))),
          h("td", {}, statusBadge(job.status), job.error ? h("div", { class: "small error-text" }, job.error.slice(0, 80)) : null),
          progressCell(job),
          h("td", { class: "small" }, designText(spec)),
          h("td", { class: "num" }, fmt(head?.wear)),
          h("td", { class: "num" }, fmt(head?.creep)),
          h("td", { class: "num" }, fmt(head?.pen)),
          h("td", { class: "small" }, fmtTime(job.created_at)),
        );
      }),
    );
    tbody.replaceChildren(...rows);
    if (!rows.length) tbody.append(h("tr", {}, h("td", { colspan: 9, class: "muted" }, "No jobs yet. Submit one.")));
    const active = page.items.some((j) => !FINAL.has(j.status));
    // back off while everything listed is finished; back to fast as soon as something runs
    interval = active ? FAST_MS : Math.min(SLOW_MS, interval * 2);
    info.textContent = `${page.total} job(s); next refresh in ${Math.round(interval / 1000)} s`;
    info.dataset.interval = String(interval);
    return interval;
  };

  // the list keeps polling through any failure (a job list always exists): the message stays
  // above the last rows shown until a refresh succeeds
  const onError = (err) => {
    banner.replaceChildren(failureBox(err, "the job list"));
    return true;
  };
  let stop = poller(refresh, 0, onError);
  filter.addEventListener("change", () => {
    status = filter.value;
    history.replaceState(null, "", status ? `/?status=${status}` : "/");
    stop();
    interval = FAST_MS;
    stop = poller(refresh, 0, onError);
  });
  return () => stop();
}
