// The hand at a grasp: one group per link at its world pose, holding the link's visual mesh (STL,
// at visual_origin) and its collision shapes (boxes, spheres at their origins).
import { BoxGeometry, Group, Mesh, MeshStandardMaterial, SphereGeometry, Vector3 } from 'three';
import { STLLoader } from 'three/examples/jsm/loaders/STLLoader.js';
import { base64ToBuffer, matrixFrom } from './util.js';

export class HandModel {
  constructor(hand) {
    this.hand = hand;
    this.links = Array.isArray(hand.links) ? hand.links : [];
    this.tipLinks = Array.isArray(hand.tip_links) ? hand.tip_links : [];
    this.poses = Array.isArray(hand.poses) ? hand.poses : [];
    const loader = new STLLoader();
    // Geometries parsed once, shared by every grasp's hand.
    this.meshGeo = this.links.map((l) => {
      if (typeof l.mesh_stl_base64 !== 'string' || l.mesh_stl_base64.length === 0) return null;
      try {
        const g = loader.parse(base64ToBuffer(l.mesh_stl_base64));
        g.computeVertexNormals();
        return g;
      } catch (e) {
        console.warn(`fcgrasp: link ${l.name}: unreadable STL`);
        return null;
      }
    });
    this.hasMeshes = this.meshGeo.some(Boolean);
    this.meshMat = new MeshStandardMaterial({ color: 0xc9ccd1, metalness: 0.1, roughness: 0.6, transparent: true, opacity: 0.45, depthWrite: false });
    this.boxMat = new MeshStandardMaterial({ color: 0x8fb3d9, metalness: 0.0, roughness: 0.8, transparent: true, opacity: 0.55 });
    this.tipMat = new MeshStandardMaterial({ color: 0xf2b36b, metalness: 0.0, roughness: 0.8, transparent: true, opacity: 0.6 });
  }

  poseOf(k) {
    const p = this.poses[k];
    return Array.isArray(p) && p.length === this.links.length ? p : null;
  }

  // A Group for grasp k, or null when the payload has no pose for it.
  build(k, showMeshes) {
    const pose = this.poseOf(k);
    if (!pose) return null;
    const root = new Group();
    root.name = 'hand';
    const tipSet = new Set(this.tipLinks);
    root.userData.linkGroups = [];
    this.links.forEach((l, i) => {
      const lg = new Group();
      lg.name = l.name || `link${i}`;
      lg.matrixAutoUpdate = false;
      lg.matrix.copy(matrixFrom(pose[i]));
      const meshes = new Group();
      const shapes = new Group();
      meshes.name = 'visual';
      shapes.name = 'collision';
      if (this.meshGeo[i]) {
        const m = new Mesh(this.meshGeo[i], this.meshMat);
        m.matrixAutoUpdate = false;
        m.matrix.copy(matrixFrom(l.visual_origin));
        meshes.add(m);
      }
      const mat = tipSet.has(i) ? this.tipMat : this.boxMat;
      const tipShapes = [];
      for (const b of l.boxes || []) {
        const s = b.size || [0, 0, 0];
        const m = new Mesh(new BoxGeometry(Math.max(s[0], 1e-6), Math.max(s[1], 1e-6), Math.max(s[2], 1e-6)), mat);
        m.matrixAutoUpdate = false;
        m.matrix.copy(matrixFrom(b.origin));
        shapes.add(m);
        tipShapes.push(m);
      }
      const spheres = [];
      for (const sp of l.spheres || []) {
        const m = new Mesh(new SphereGeometry(Math.max(sp.radius, 1e-6), 20, 14), mat);
        m.matrixAutoUpdate = false;
        m.matrix.copy(matrixFrom(sp.origin));
        shapes.add(m);
        spheres.push(m);
      }
      lg.userData.spheres = spheres;
      lg.userData.boxes = tipShapes;
      lg.userData.visual = meshes;
      lg.add(meshes, shapes);
      // Without a mesh the link is drawn by its collision shapes whatever the toggle says.
      const hasMesh = !!this.meshGeo[i];
      meshes.visible = hasMesh && showMeshes;
      shapes.visible = !hasMesh || !showMeshes;
      lg.userData.hasMesh = hasMesh;
      root.add(lg);
      root.userData.linkGroups.push(lg);
    });
    root.updateMatrixWorld(true);
    return root;
  }

  static setMeshes(root, showMeshes) {
    for (const lg of root.userData.linkGroups) {
      const [meshes, shapes] = lg.children;
      meshes.visible = lg.userData.hasMesh && showMeshes;
      shapes.visible = !lg.userData.hasMesh || !showMeshes;
    }
  }

  // Per contact i, the world centre of the drawn tip that takes it: the link named by the grasp's
  // hand.fingers[i] (grasps.json: the tip link taking contact i), else tip_links[i]. The centre is
  // the link's first sphere, else its first box, else the centre of its visual mesh's bounding box,
  // else the link frame's origin, all from matrixWorld.
  tipCentres(root, grasp) {
    root.updateMatrixWorld(true);
    const names = grasp && grasp.hand && Array.isArray(grasp.hand.fingers) ? grasp.hand.fingers : null;
    const byName = (n) => this.links.findIndex((l) => l.name === n);
    const order = names && names.length === 4 && names.every((n) => byName(n) >= 0) ? names.map(byName) : this.tipLinks;
    return order.map((li) => {
      const lg = root.userData.linkGroups[li];
      if (!lg) return null;
      const v = new Vector3();
      const s = lg.userData.spheres[0] || lg.userData.boxes[0];
      if (s) return v.setFromMatrixPosition(s.matrixWorld).toArray();
      const m = lg.userData.visual.children[0];
      if (m) {
        m.geometry.computeBoundingBox();
        return m.geometry.boundingBox.getCenter(v).applyMatrix4(m.matrixWorld).toArray();
      }
      return v.setFromMatrixPosition(lg.matrixWorld).toArray();
    });
  }
}
