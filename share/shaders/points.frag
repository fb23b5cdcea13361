// Point splats: pass 0 writes only depth (pushed back, the visibility pass of surface splatting),
// pass 1 adds Gaussian-weighted positions and normals of the splats within that depth to the
// accumulation targets (normalised by the renderer), pass 2 draws opaque sprites shaded as spheres.
in vec2 vLocal;
in vec3 vWorld;
flat in vec3 vNormal;
uniform int uPass;
layout(location = 0) out vec4 outPosition;  // pass 1: sum w p, sum w
layout(location = 1) out vec4 outNormal;    // pass 1: sum w n
void main() {
  float r2 = dot(vLocal, vLocal);
  if (r2 > 1.0) discard;
  if (uPass == 0) return;
  vec3 dir = viewRayThrough(vWorld);
  if (uPass == 1) {
    float w = exp(-2.0 * r2);  // a Gaussian cut at the rim
    vec3 n = dot(vNormal, dir) > 0.0 ? -vNormal : vNormal;
    outPosition = vec4(w * vWorld, w);
    outNormal = vec4(w * n, 0.0);
    return;
  }
  // A sphere impostor in the frame of this pixel's ray (off-axis, uRight and uUp lean along it).
  vec3 lateral = vLocal.x * uRight + vLocal.y * uUp;
  lateral -= dot(lateral, dir) * dir;
  vec3 n = normalize(lateral - sqrt(1.0 - r2) * dir);
  outPosition = vec4(vWorld, 1.0);
  outNormal = vec4(n, 0.0);
}
