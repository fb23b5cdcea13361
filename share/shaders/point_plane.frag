// The nearest tangent-plane disc's slot per pixel (point_plane.vert); -1 where none (the clear).
flat in int vSlot;
in vec2 vDisc;
layout(location = 0) out int outSlot;
void main() {
  if (dot(vDisc, vDisc) > 1.0) discard;
  outSlot = vSlot;
}
