// The worn cup in 3D (three.js, WebGL): the bearing surface with a nodal field as vertex
// colours, rotated and zoomed with the mouse (OrbitControls). Cup frame: z is the cup axis.
import * as THREE from "three";
import { OrbitControls } from "/ui/static/vendor/three/OrbitControls.js";
import { normaliser, viridis } from "./colormap.js";

export class Cup3D {
  constructor(host, mesh) {
    this.host = host;
    const width = host.clientWidth || 480;
    const height = Math.round(Math.min(480, width * 0.8));
    // preserveDrawingBuffer: the canvas can be read back (tests, "save image as")
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    this.renderer.setSize(width, height);
    this.renderer.setClearColor(0xf4f5f7);
    this.canvas = this.renderer.domElement;
    this.canvas.className = "cup3d";
    host.append(this.canvas);

    const positions = new Float32Array(mesh.vertices_mm.flat());
    const index = mesh.faces.flat();
    this.geometry = new THREE.BufferGeometry();
    this.geometry.setAttribute("position", new THREE.BufferAttribute(positions, 3));
    this.geometry.setIndex(index);
    this.geometry.computeVertexNormals();
    this.colours = new Float32Array(positions.length);
    this.geometry.setAttribute("color", new THREE.BufferAttribute(this.colours, 3));
    this.geometry.computeBoundingSphere();
    const radius = this.geometry.boundingSphere.radius || 15;

    this.scene = new THREE.Scene();
    const material = new THREE.MeshLambertMaterial({ vertexColors: true, side: THREE.DoubleSide });
    this.scene.add(new THREE.Mesh(this.geometry, material));
    this.scene.add(new THREE.AmbientLight(0xffffff, 1.6));
    const light = new THREE.DirectionalLight(0xffffff, 1.4);
    light.position.set(0, -1, -2);
    this.scene.add(light);

    // looking into the cup from below its opening, tilted so the rim shows
    this.camera = new THREE.PerspectiveCamera(40, width / height, radius / 100, radius * 20);
    this.camera.position.set(radius * 1.2, -radius * 1.6, -radius * 2.2);
    this.camera.up.set(0, 0, 1);
    this.controls = new OrbitControls(this.camera, this.canvas);
    this.controls.target.set(0, 0, radius * 0.4);
    this.controls.update();
    this.controls.addEventListener("change", () => this.render());
  }

  // Colour the vertices by `values` over [lo, hi].
  setField(values, lo, hi) {
    const norm = normaliser(lo, hi);
    const c = new THREE.Color();
    for (let i = 0; i < values.length; i++) {
      const [r, g, b] = viridis(norm(values[i]));
      // the map's sRGB colours, to the linear space three.js shades in
      c.setRGB(r / 255, g / 255, b / 255, THREE.SRGBColorSpace);
      this.colours[3 * i] = c.r;
      this.colours[3 * i + 1] = c.g;
      this.colours[3 * i + 2] = c.b;
    }
    this.geometry.attributes.color.needsUpdate = true;
    this.render();
  }

  render() {
    this.renderer.render(this.scene, this.camera);
  }

  destroy() {
    this.controls.dispose();
    this.geometry.dispose();
    this.renderer.dispose();
    this.canvas.remove();
  }
}
