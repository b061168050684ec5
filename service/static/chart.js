// Line charts (uPlot) that can be fed new data as a job's series grows.
import uPlot from "uplot";

export const COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf"];

// A y scale's range that shows the axis before there is data (0..1) and starts at zero for
// data that does not go below it, as the report's figures do.
function fromZero(_u, min, max) {
  if (min === null || max === null || !Number.isFinite(min) || !Number.isFinite(max)) return [0, 1];
  const lo = Math.min(0, min);
  const hi = max > lo ? max + 0.05 * (max - lo) : lo + 1;
  return [lo, hi];
}

// A chart in `host`: x label, series [{label, scale?, color?, dash?}], axes {y: label, y2?: label}.
// xMax: the x axis spans 0..xMax before the data reaches it (a running job's total cycles), so
// the axes are drawn before the first point. xTicks: ticks at exactly these x values (a sweep's
// grid values), labelled as given, instead of uPlot's rounded ones.
export class Chart {
  constructor(host, { title, xLabel, series, yLabel, y2Label, points = false, onClickPoint, xMax, xTicks }) {
    this.host = host;
    this.box = document.createElement("div");
    this.box.className = "chart";
    host.append(this.box);
    const width = Math.max(320, Math.floor(host.clientWidth || 560) - 8);
    const xAxis = { label: xLabel, labelSize: 30, size: 44 };
    if (xTicks) {
      xAxis.splits = () => xTicks;
      xAxis.values = (_u, splits) => splits.map((v) => String(v));
    }
    const axes = [xAxis, { label: yLabel, labelSize: 30, size: 64, scale: "y" }];
    if (y2Label) axes.push({ label: y2Label, labelSize: 30, size: 64, scale: "y2", side: 1, grid: { show: false } });
    const xScale = { time: false };
    if (xMax) xScale.range = (_u, min, max) => [0, Math.max(xMax, Number.isFinite(max) ? max : 0)];
    else if (xTicks) {
      const span = Math.max(...xTicks) - Math.min(...xTicks) || 1;
      xScale.range = () => [Math.min(...xTicks) - 0.05 * span, Math.max(...xTicks) + 0.05 * span];
    }
    this.opts = {
      title,
      width,
      height: 260,
      scales: y2Label ? { x: xScale, y: { range: fromZero }, y2: { range: fromZero } } : { x: xScale, y: { range: fromZero } },
      axes,
      series: [
        { label: xLabel },
        ...series.map((s, i) => ({
          label: s.label,
          scale: s.scale || "y",
          stroke: s.color || COLORS[i % COLORS.length],
          width: 2,
          dash: s.dash,
          spanGaps: true,
          points: { show: points || undefined, size: 7 },
        })),
      ],
      legend: { live: false },
      cursor: { drag: { x: true, y: false } },
    };
    this.data = [[], ...series.map(() => [])];
    this.plot = new uPlot(this.opts, this.data, this.box);
    if (onClickPoint) {
      this.plot.over.addEventListener("click", () => {
        const idx = this.plot.cursor.idx;
        if (idx === null || idx === undefined) return;
        // the series whose point at idx is nearest the pointer, in pixels
        let best = null;
        let bestDist = 20;
        this.plot.series.forEach((s, i) => {
          const v = i > 0 ? this.data[i][idx] : null;
          if (v === null || v === undefined) return;
          const dist = Math.abs(this.plot.valToPos(v, s.scale) - this.plot.cursor.top);
          if (dist < bestDist) [best, bestDist] = [i - 1, dist];
        });
        if (best !== null) onClickPoint(idx, best);
      });
    }
    this.box.uplot = this.plot; // what the tests read the drawn axis labels from
    this.box.dataset.points = "0";
    this.box.dataset.series = String(series.length);
  }

  // data: [xs, ys1, ys2, ...] (plain arrays, equal length)
  setData(data) {
    this.data = data;
    this.plot.setData(data);
    this.box.dataset.points = String(data[0].length);
  }

  resize() {
    const width = Math.max(320, Math.floor(this.host.clientWidth || 560) - 8);
    this.plot.setSize({ width, height: 260 });
  }

  destroy() {
    this.plot.destroy();
    this.box.remove();
  }
}
