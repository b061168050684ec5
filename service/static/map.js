// A flat map of a nodal field on the bearing surface, as the paper's Fig. 5 shows it and as
// reports/plots.py draws it: azimuthal equidistant about the cup pole. A node at polar angle
// theta from the cup axis (+z) and azimuth phi = atan2(y, x) sits at (theta cos phi,
// theta sin phi) [deg]: the pole in the centre, the rim (theta = 90 deg) the outer circle, x to
// the right and y up (the cup seen from its back). The load line meets the surface at
// theta = inclination, phi = 180 deg.
import { normaliser, viridis } from "./colormap.js";

export function project([x, y, z]) {
  const r = Math.hypot(x, y, z);
  const theta = (Math.acos(Math.min(1, Math.max(-1, z / r))) * 180) / Math.PI;
  const phi = Math.atan2(y, x);
  return [theta * Math.cos(phi), theta * Math.sin(phi)];
}

export class PolarMap {
  constructor(host, mesh, inclinationDeg) {
    this.size = Math.min(480, host.clientWidth || 420);
    this.canvas = document.createElement("canvas");
    const ratio = window.devicePixelRatio || 1;
    this.canvas.width = this.size * ratio;
    this.canvas.height = this.size * ratio;
    this.canvas.style.width = `${this.size}px`;
    this.canvas.style.height = `${this.size}px`;
    this.canvas.className = "polarmap";
    this.ctx = this.canvas.getContext("2d");
    this.ctx.scale(ratio, ratio);
    host.append(this.canvas);
    this.points = mesh.vertices_mm.map(project);
    this.faces = mesh.faces;
    this.inclination = inclinationDeg;
    const extent = Math.max(90, ...this.points.map(([u, v]) => Math.hypot(u, v)));
    this.scale = (this.size / 2 - 28) / extent; // px per degree, room for the labels
  }

  px([u, v]) {
    return [this.size / 2 + u * this.scale, this.size / 2 - v * this.scale];
  }

  // Fill every triangle with the colour of its mean value over [lo, hi].
  draw(values, lo, hi) {
    const { ctx, size } = this;
    const norm = normaliser(lo, hi);
    ctx.clearRect(0, 0, size, size);
    ctx.fillStyle = "#fff";
    ctx.fillRect(0, 0, size, size);
    for (const [a, b, c] of this.faces) {
      const [r, g, bl] = viridis(norm((values[a] + values[b] + values[c]) / 3));
      const colour = `rgb(${r},${g},${bl})`;
      ctx.fillStyle = colour;
      ctx.strokeStyle = colour; // closes the hairline seams between triangles
      ctx.lineWidth = 0.6;
      ctx.beginPath();
      for (const [k, i] of [a, b, c].entries()) {
        const [x, y] = this.px(this.points[i]);
        if (k === 0) ctx.moveTo(x, y);
        else ctx.lineTo(x, y);
      }
      ctx.closePath();
      ctx.fill();
      ctx.stroke();
    }
    this.grid();
  }

  grid() {
    const { ctx, size } = this;
    const c = size / 2;
    ctx.strokeStyle = "rgba(0,0,0,0.45)";
    ctx.fillStyle = "#222";
    ctx.lineWidth = 1;
    ctx.font = "12px system-ui, sans-serif";
    for (const theta of [30, 60, 90]) {
      ctx.beginPath();
      ctx.arc(c, c, theta * this.scale, 0, 2 * Math.PI);
      ctx.stroke();
      this.label(`${theta}°`, c + theta * this.scale * Math.SQRT1_2 + 3, c - theta * this.scale * Math.SQRT1_2 - 3);
    }
    ctx.beginPath();
    ctx.moveTo(c - 90 * this.scale, c);
    ctx.lineTo(c + 90 * this.scale, c);
    ctx.moveTo(c, c - 90 * this.scale);
    ctx.lineTo(c, c + 90 * this.scale);
    ctx.stroke();
    this.label("pole", c + 3, c + 14);
    ctx.fillText("x", size - 16, c - 4);
    ctx.fillText("y", c + 4, 14);
    // the load line's point: polar angle = inclination, azimuth 180 deg
    const [lx, ly] = this.px([-this.inclination, 0]);
    ctx.strokeStyle = "#e00";
    ctx.lineWidth = 2.5;
    ctx.beginPath();
    ctx.moveTo(lx - 6, ly - 6);
    ctx.lineTo(lx + 6, ly + 6);
    ctx.moveTo(lx + 6, ly - 6);
    ctx.lineTo(lx - 6, ly + 6);
    ctx.stroke();
    ctx.fillStyle = "#e00";
    ctx.fillText(`load line (${this.inclination}° from the pole)`, 6, size - 8);
  }

  // Text with a white halo, legible on any colour of the map.
  label(text, x, y, colour = "#111") {
    const { ctx } = this;
    ctx.save();
    ctx.lineWidth = 3;
    ctx.strokeStyle = "rgba(255,255,255,0.85)";
    ctx.strokeText(text, x, y);
    ctx.fillStyle = colour;
    ctx.fillText(text, x, y);
    ctx.restore();
  }

  destroy() {
    this.canvas.remove();
  }
}
