// Runs one shared kernel over a table of inputs, one invocation per row, so tests can compare the
// float GLSL build of each kernel with its double C++ build (tests/twins_test.cpp). uKernel picks
// the kernel; each row's inputs are eight vec4s, its outputs four.
layout(local_size_x = 1) in;
uniform int uKernel;
layout(std430, binding = 0) readonly buffer Inputs { vec4 inputs[]; };
layout(std430, binding = 1) readonly buffer Points { vec4 points[]; };  // xyz, weight
layout(std430, binding = 2) writeonly buffer Outputs { vec4 outputs[]; };

KCONST int PROBE_EIGENVECTOR = 0;  // in: columns of a 3x3 matrix, guess; out: vector
KCONST int PROBE_SOLVE4 = 1;       // in: columns of a 4x4 matrix, b; out: x, status
KCONST int PROBE_BRENT = 2;        // in: (c, a, s, tol), (lo, hi, x0, maxIterations); out: (x, f, evaluations, converged)
KCONST int PROBE_RAY = 3;          // in: q, u, w, n, coeff, r, dir; out: (s, met)
KCONST int PROBE_PLANE = 4;        // in: (first, count), normal, about; out: (W, offset, status, count), covariance columns
KCONST int PROBE_QUADRIC = 5;      // in: (first, count, h), q, n; out: coeff, (status, count, W)
KCONST int PROBE_CROSSING = 6;     // in: (fm2, fm, f0, f1), (f2, f3, iso, order), (six); out: (t, profile t)

vec4 row(int i) { return inputs[gl_GlobalInvocationID.x * 8u + uint(i)]; }
void emit(int i, vec4 v) { outputs[gl_GlobalInvocationID.x * 4u + uint(i)] = v; }

// The Brent probe minimises (x - c)^4 + a (x - c)^2 + s x.
float probeFunction(vec4 p, float x, out float df) {
  float d = x - p.x;
  df = 4.0 * d * d * d + 2.0 * p.y * d + p.z;
  return d * d * d * d + p.y * d * d + p.z * x;
}

void main() {
  if (uKernel == PROBE_EIGENVECTOR) {
    emit(0, vec4(smallestEigenvector(mat3(row(0).xyz, row(1).xyz, row(2).xyz), row(3).xyz), 0.0));
  } else if (uKernel == PROBE_SOLVE4) {
    Solve4 s = solveSymmetric4(mat4(row(0), row(1), row(2), row(3)), row(4));
    emit(0, s.x);
    emit(1, vec4(float(s.status)));
  } else if (uKernel == PROBE_BRENT) {
    vec4 f = row(0), b = row(1);
    BrentSearch s;
    float d0;
    float f0 = probeFunction(f, b.z, d0);
    brentStart(s, b.x, b.y, b.z, f0, d0, f.w, int(b.w));
    for (int k = 0; k < int(b.w); ++k) {
      if (!brentPropose(s)) break;
      float du;
      float fu = probeFunction(f, s.u, du);
      brentTell(s, fu, du);
    }
    emit(0, vec4(s.x, s.fx, float(s.evaluations), s.converged ? 1.0 : 0.0));
  } else if (uKernel == PROBE_RAY) {
    LocalPolynomial p;
    p.q = row(0).xyz;
    p.u = row(1).xyz;
    p.w = row(2).xyz;
    p.n = row(3).xyz;
    p.coeff = row(4);
    float s;
    bool met = intersectRayPolynomial(p, row(5).xyz, row(6).xyz, s);
    emit(0, vec4(met ? s : 0.0, met ? 1.0 : 0.0, 0.0, 0.0));
  } else if (uKernel == PROBE_PLANE) {
    PlaneFit f;
    planeFitInit(f);
    int first = int(row(0).x), count = int(row(0).y);
    for (int i = 0; i < count; ++i) planeFitAdd(f, points[first + i].xyz, points[first + i].w);
    int status = planeFitFinalize(f);
    float offset = status == FIT_OK ? planeFitOffset(f, row(1).xyz) : 0.0;
    mat3 c = planeFitCovarianceAbout(f, row(2).xyz);
    emit(0, vec4(f.W, offset, float(status), float(f.count)));
    emit(1, vec4(c[0], 0.0));
    emit(2, vec4(c[1], 0.0));
    emit(3, vec4(c[2], 0.0));
  } else if (uKernel == PROBE_QUADRIC) {
    QuadricFit f;
    int first = int(row(0).x), count = int(row(0).y);
    quadricFitInit(f, row(1).xyz, row(2).xyz, row(0).z);
    for (int i = 0; i < count; ++i) quadricFitAdd(f, points[first + i].xyz - f.poly.q, points[first + i].w);
    int status = quadricFitFinalize(f);
    emit(0, f.poly.coeff);
    emit(1, vec4(float(status), float(f.count), f.W, 0.0));
  } else if (uKernel == PROBE_CROSSING) {
    vec4 a = row(0), b = row(1);
    float t = crossingAlongEdge(a.x, a.y, a.z, a.w, b.x, b.y, row(2).x > 0.5, b.z, int(b.w));
    emit(0, vec4(t, profileCrossing(a.x, a.y, a.z, a.w, b.x, b.y, b.z), 0.0, 0.0));
  }
}
