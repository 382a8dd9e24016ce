"""SSI-cov of `maglev frequency` against an independent numpy implementation (methods.md §1
oracle): on a small record, the poles at a fixed order agree to 1e-8 relative.

The numpy side is the textbook form: correlations by direct sums, the block Toeplitz matrix, a
full SVD, O_n = U_n S_n^{1/2}, A = pinv(O_n without its last l rows) @ (O_n without its first l
rows), eigenvalues, f = |ln(lambda)|/(2 pi dt), zeta = -Re ln(lambda)/|ln(lambda)|. maglev uses
FFT correlations, one QR for all orders and the similar matrix of the unscaled U (see
src/analysis/modal/ssi/subspace.rs); its poles are read from the stabilisation diagram stored in
the modal table's metadata.

Run by tests/interop.rs as: python3 check_ssi.py MAGLEV_BINARY WORK_DIR
"""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

maglev, work = sys.argv[1], Path(sys.argv[2])
FS, N, BLOCK_ROWS, ORDER, MAX_DAMPING = 10.0, 6000, 10, 6, 0.2
BAND = (0.05, 4.9)

# three modes as AR(2) modal coordinates (poles exactly exp(mu dt)), three channels, noise
rng = np.random.default_rng(11)
dt = 1.0 / FS
q = np.zeros((3, N + 500))
for m, (f, z) in enumerate([(1.0, 0.02), (2.3, 0.03), (3.7, 0.02)]):
    w = 2 * np.pi * f
    lam = np.exp((-z * w + 1j * w * np.sqrt(1 - z * z)) * dt)
    a1, a2 = 2 * lam.real, -abs(lam) ** 2
    e = rng.standard_normal(N + 500)
    for k in range(2, N + 500):
        q[m, k] = a1 * q[m, k - 1] + a2 * q[m, k - 2] + e[k]
phi = np.array([[1.0, 0.6, -0.4], [0.5, -1.0, 0.8], [-0.3, 0.7, 1.0]])
y = phi @ q[:, 500:] + 0.05 * rng.standard_normal((3, N))

with open(work / "ssi_record.csv", "w") as fh:
    fh.write("a,b,c\n")
    for k in range(N):
        fh.write(",".join("%.17g" % v for v in y[:, k]) + "\n")

p = subprocess.run(
    [maglev, "frequency", "ssi_record.csv", "--columns", "a,b,c", "--fs", "10", "--method", "auto",
     "--decimate", "1", "--block-rows", str(BLOCK_ROWS), "--max-order", str(ORDER),
     "--band", "%g,%g" % BAND, "--bootstrap", "0", "--out", "ssi.parquet"],
    cwd=work, capture_output=True, text=True)
if p.returncode != 0:
    raise SystemExit(f"maglev frequency failed: {p.stderr}")
md = {k.decode(): v.decode() for k, v in pq.read_metadata(work / "ssi.parquet").metadata.items()}
diagram = json.loads(md["ssi_stabilisation_json"])
ours = sorted((f, z) for o, f, z in zip(diagram["order"], diagram["frequency_hz"],
                                         diagram["damping_ratio"]) if o == ORDER)

# the independent implementation
l = 3
x = y - y.mean(axis=1, keepdims=True)
x = x / x.std(axis=1, keepdims=True)
R = [x[:, i:] @ x[:, :N - i].T / (N - i) for i in range(2 * BLOCK_ROWS)]
T = np.zeros((l * BLOCK_ROWS, l * BLOCK_ROWS))
for pp in range(BLOCK_ROWS):
    for qq in range(BLOCK_ROWS):
        T[pp * l:(pp + 1) * l, qq * l:(qq + 1) * l] = R[BLOCK_ROWS + pp - qq]
U, S, _ = np.linalg.svd(T)
O = U[:, :ORDER] * np.sqrt(S[:ORDER])
A = np.linalg.pinv(O[:-l]) @ O[l:]
lam = np.linalg.eigvals(A)
mu = np.log(lam[lam.imag > 0]) / dt
f_np, z_np = np.abs(mu) / (2 * np.pi), -mu.real / np.abs(mu)
keep = (f_np >= BAND[0]) & (f_np <= BAND[1]) & (z_np > 0) & (z_np <= MAX_DAMPING)
theirs = sorted(zip(f_np[keep], z_np[keep]))

failures = []
if len(ours) != len(theirs) or len(ours) < 3:
    failures.append(f"order {ORDER}: maglev poles {ours} vs numpy {theirs}")
else:
    for (f1, z1), (f2, z2) in zip(ours, theirs):
        if abs(f1 - f2) > 1e-8 * f2 or abs(z1 - z2) > 1e-8 * z2:
            failures.append(f"pole f {f1} vs {f2}, zeta {z1} vs {z2}")
    print("max relative deviation: f %.2e, zeta %.2e" % (
        max(abs(a[0] - b[0]) / b[0] for a, b in zip(ours, theirs)),
        max(abs(a[1] - b[1]) / b[1] for a, b in zip(ours, theirs))))
if failures:
    print("\n".join(failures))
    raise SystemExit(1)
print("all checks passed")
