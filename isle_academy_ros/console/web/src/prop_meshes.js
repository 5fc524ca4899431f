// The OBJ files of mesh props, fetched from the bridge (`/meshes/`, the scenarios' meshes
// folder) and parsed with three's OBJLoader into one triangle geometry per file, vertices
// in m in the prop's own frame, as PyBullet loads the same file. Each file is fetched once.
import * as THREE from 'three';
import { OBJLoader } from 'three/examples/jsm/loaders/OBJLoader.js';
import { mergeGeometries } from 'three/examples/jsm/utils/BufferGeometryUtils.js';

export const MESH_URL_PREFIX = '/meshes/';
const MESH_FOLDER = '/meshes/';   // scenarios name their OBJ files inside `meshes/`
const cache = new Map();          // url → Promise<BufferGeometry>

// The URL of a scene's `mesh_path` (an absolute path on the bridge's machine, inside the
// scenarios' `meshes/` folder), or null when it is not inside such a folder.
export function meshUrl(meshPath) {
  if (typeof meshPath !== 'string') return null;
  const path = meshPath.replaceAll('\\', '/');
  const at = path.lastIndexOf(MESH_FOLDER);
  if (at < 0) return null;
  const relative = path.slice(at + MESH_FOLDER.length);
  return MESH_URL_PREFIX + relative.split('/').map(encodeURIComponent).join('/');
}

function triangles(group) {
  const parts = [];
  group.traverse((child) => {
    if (!child.isMesh) return;
    const part = new THREE.BufferGeometry();
    part.setAttribute('position', child.geometry.getAttribute('position'));
    parts.push(part);
  });
  if (!parts.length) throw new Error('the OBJ file has no faces');
  const geometry = parts.length === 1 ? parts[0] : mergeGeometries(parts);
  geometry.computeVertexNormals();   // flat shading: the triangles are not indexed
  geometry.computeBoundingBox();
  return geometry;
}

// A promise of the file's geometry (shared: clone it before changing it).
export function loadMeshGeometry(url) {
  if (!cache.has(url)) {
    const loading = new OBJLoader().loadAsync(url).then(triangles);
    loading.catch(() => cache.delete(url));   // a later scene may try again
    cache.set(url, loading);
  }
  return cache.get(url);
}
