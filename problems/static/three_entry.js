// Entry of the vendored three.js bundle (three_bundle.min.js): the parts of three.js and its
// OrbitControls addon that viewer.js uses, exposed as one global, window.MKTHREE.
// Rebuild (see README.md in this folder) after changing this list or the three.js version.
export {
  AmbientLight, AxesHelper, Box3, BoxGeometry, BufferAttribute, BufferGeometry, CapsuleGeometry, Color,
  CylinderGeometry, DirectionalLight, DoubleSide, ExtrudeGeometry, Float32BufferAttribute, GridHelper, Group,
  HemisphereLight, Line, LineBasicMaterial, LineSegments, EdgesGeometry, Matrix4, Mesh, MeshStandardMaterial,
  Path, PerspectiveCamera, PlaneGeometry, Quaternion, REVISION, Scene, Shape, SphereGeometry, SRGBColorSpace,
  Vector2, Vector3, WebGLRenderer,
} from 'three';
export { OrbitControls } from 'three/addons/controls/OrbitControls.js';
