#!/usr/bin/env bash
# liggghts_thin_silo.sh — the thin rectangular silo of include/siloflow/sphere_silo.h run by
# LIGGGHTS (Debian package `liggghts`, optional: scripts/install-deps.sh with
# SF_WITH_LIGGGHTS=1), the peer of bench/liggghts_peer.c (docs/discrete-3d.md, "The LIGGGHTS
# peer"). Writes a LIGGGHTS input, runs it on one process, prints the mass flow rate and the
# wall time of the discharge.
#
#   bench/peers/liggghts_thin_silo.sh [KEY=VALUE ...]
#
# Keys (SI units; defaults: sf_sphere_silo_default_params, 1500 beads): L W H y0 D (silo and
# window), d dispersion rho_p mu mu_w g (beads, friction, gravity), N (beads), seed,
# data (a LIGGGHTS data file of the deposit to start from: atom-ID type diameter density x y z;
# without it N beads are inserted at random, at once, in the closed silo extended to the height
# 2 H (the beads above H fall into it), and settled), settle (s of
# settling with the door shut, default 0.4 without data, 0.05 with it), T (s of discharge),
# skip (s; Q over [skip, T]), E (Young's modulus, Pa), nu, e (restitution), dt (s), dir (work
# directory, default a new temporary one).
#
# Contact law: Hertz (pair gran model hertz tangential history): no stiffness to tune, only E,
# nu and e. E = 5e6 Pa (a soft glass, the usual DEM choice: the Rayleigh time of a 1.13 mm bead
# is then 6e-5 s and dt = 1e-5 s is 16 % of it, 24 steps per collision at 0.1 m/s; the
# overlap under a 20 mm column is about 0.5 % of d). e = 0.3: LIGGGHTS cannot take e = 0, the
# contact dynamics' value. Walls: floor, left, front and back are primitive planes; the right
# wall x = L is a mesh of two rectangles around the window [y0, y0 + D] (over the whole
# thickness, sharp edges: the aperture is D at the plane x = L, as it is at the plane of
# siloflow's edge axes), and a door mesh shuts the window until the discharge's t = 0. A bead
# whose centre crosses the plane x = L + d_M / 2 (beyond reach of the wall) is counted with its
# mass and deleted (fix massflow/mesh): no re-insertion, the column goes down by the mass out.
# Output: lines "t M n" (s, kg, beads) every 5 ms of the discharge in DIR/flow.txt, and
#   Q = ... kg/s over [skip, T] s; N0 beads, n out; discharge wall ... s (LIGGGHTS' loop time)
set -euo pipefail

L=0.040 W=3.5e-3 H=0.060 y0=5e-3 D=6e-3
d=1.129e-3 dispersion=0.2 rho_p=2500 mu=0.4 mu_w=0.5 g=9.81
N=1500 seed=1 data="" settle="" T=0.4 skip=0.1
E=5e6 nu=0.3 e=0.3 dt=1e-5 dir=""
for kv in "$@"; do
  case "$kv" in
    L=*|W=*|H=*|y0=*|D=*|d=*|dispersion=*|rho_p=*|mu=*|mu_w=*|g=*|N=*|seed=*|data=*|settle=*|T=*|skip=*|E=*|nu=*|e=*|dt=*|dir=*)
      declare "${kv%%=*}=${kv#*=}" ;;
    *) echo "liggghts_thin_silo.sh: unknown argument '$kv' (KEY=VALUE, keys in the header)" >&2; exit 2 ;;
  esac
done
exe=$(command -v liggghts || command -v lmp_serial || command -v lmp_mpi || true)
if [ -z "$exe" ]; then
  echo "liggghts_thin_silo.sh: LIGGGHTS is not installed (apt-get install liggghts)" >&2
  exit 4
fi
[ -n "$dir" ] || dir=$(mktemp -d)
mkdir -p "$dir"
if [ -n "$data" ]; then
  cp "$data" "$dir/deposit.data"
  [ -n "$settle" ] || settle=0.05
else
  [ -n "$settle" ] || settle=0.4
fi

# numbers the input needs, computed once here (awk: plain floating point)
read -r dM m_out box_lo xhi yhi zhi wall_m steps_settle steps_T every <<<"$(awk \
  -v L="$L" -v W="$W" -v H="$H" -v d="$d" -v s="$dispersion" -v settle="$settle" -v T="$T" -v dt="$dt" \
  'BEGIN { dM = d * (1 + s / 2); printf "%.9g %.9g %.9g %.9g %.9g %.9g %.9g %d %d %d\n",
           dM, L + dM / 2, -2 * dM, L + 3 * dM, H + 2 * dM, W + 2 * dM, dM,
           int(settle / dt + 0.5), int(T / dt + 0.5), int(0.005 / dt + 0.5) }')"

# ASCII STL rectangles in the plane x = X over y in [Y0, Y1], z in [Z0, Z1] (normal -x)
rect_x() { # name X Y0 Y1 Z0 Z1
  awk -v n="$1" -v X="$2" -v a="$3" -v b="$4" -v c="$5" -v e="$6" 'BEGIN {
    printf "solid %s\n", n
    printf "facet normal -1 0 0\nouter loop\nvertex %.9g %.9g %.9g\nvertex %.9g %.9g %.9g\nvertex %.9g %.9g %.9g\nendloop\nendfacet\n", X, a, c, X, b, c, X, b, e
    printf "facet normal -1 0 0\nouter loop\nvertex %.9g %.9g %.9g\nvertex %.9g %.9g %.9g\nvertex %.9g %.9g %.9g\nendloop\nendfacet\n", X, a, c, X, b, e, X, a, e
    printf "endsolid %s\n", n }'
}
ytop=$(awk -v y0="$y0" -v D="$D" 'BEGIN { printf "%.9g", y0 + D }')
zlo=$(awk -v m="$wall_m" 'BEGIN { printf "%.9g", -m }')
zhi_w=$(awk -v W="$W" -v m="$wall_m" 'BEGIN { printf "%.9g", W + m }')
ylo=$(awk -v m="$wall_m" 'BEGIN { printf "%.9g", -m }')
{ rect_x below "$L" "$ylo" "$y0" "$zlo" "$zhi_w"; rect_x above "$L" "$ytop" "$H" "$zlo" "$zhi_w"; } >"$dir/right.stl"
rect_x door "$L" "$y0" "$ytop" "$zlo" "$zhi_w" >"$dir/door.stl"
rect_x outlet "$m_out" "$ylo" "$H" "$zlo" "$zhi_w" >"$dir/outlet.stl"

if [ -z "$data" ]; then # room above the silo for the random insertion
  yhi=$(awk -v H="$H" -v m="$wall_m" 'BEGIN { printf "%.9g", 2 * H + 2 * m }')
fi
if [ -n "$data" ]; then
  create="read_data deposit.data"
  insert=""
  uninsert=""
else
  create="create_box 2 box"
  uninsert="unfix ins"
  # five sizes across d (1 +- dispersion/2), equal numbers: mass fractions ~ r^3
  insert=$(awk -v d="$d" -v s="$dispersion" -v rho="$rho_p" -v seed="$seed" -v N="$N" \
    -v L="$L" -v W="$W" -v H="$H" -v dM="$dM" '
  function prime_from(n,   k) { # LIGGGHTS takes only prime seeds > 10000
    for (;; n++) { for (k = 2; k * k <= n && n % k; k++); if (k * k > n) return n }
  }
  BEGIN {
    tot = 0
    for (k = 0; k < 5; k++) { r[k] = d / 2 * (1 + s / 2 * (2 * (k + 0.5) / 5 - 1)); tot += r[k] ^ 3 }
    p = 15485863
    for (k = 0; k < 5; k++) {
      p = prime_from(p + 1)
      printf "fix pts%d all particletemplate/sphere %d atom_type 1 density constant %g radius constant %.9g\n", k, p, rho, r[k]
      list = list sprintf(" pts%d %.9g", k, r[k] ^ 3 / tot)
    }
    printf "fix pdd all particledistribution/discrete %d 5%s\n", prime_from(32452843), list
    printf "region fill block %.9g %.9g %.9g %.9g %.9g %.9g units box\n", dM / 2, L - dM / 2, dM / 2, 2 * H - dM / 2, dM / 2, W - dM / 2
    printf "fix ins all insert/pack seed %d distributiontemplate pdd insert_every once overlapcheck yes all_in yes particles_in_region %d region fill\n", prime_from(86028121 + 1000 * seed), N
  }')
fi

cat >"$dir/in.thin" <<IN
# the thin silo of siloflow's sphere_silo.h (generated by bench/peers/liggghts_thin_silo.sh)
atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
region box block $box_lo $xhi $box_lo $yhi $box_lo $zhi units box
$create
neighbor $(awk -v d="$d" 'BEGIN { printf "%.9g", 0.25 * d }') bin
neigh_modify delay 0
fix m1 all property/global youngsModulus peratomtype $E $E
fix m2 all property/global poissonsRatio peratomtype $nu $nu
fix m3 all property/global coefficientRestitution peratomtypepair 2 $e $e $e $e
fix m4 all property/global coefficientFriction peratomtypepair 2 $mu $mu_w $mu_w $mu_w
pair_style gran model hertz tangential history
pair_coeff * *
timestep $dt
fix gravi all gravity $g vector 0.0 -1.0 0.0
fix floor all wall/gran model hertz tangential history primitive type 2 yplane 0.0
fix left all wall/gran model hertz tangential history primitive type 2 xplane 0.0
fix front all wall/gran model hertz tangential history primitive type 2 zplane 0.0
fix back all wall/gran model hertz tangential history primitive type 2 zplane $W
fix right all mesh/surface file right.stl type 2
fix door all mesh/surface file door.stl type 2
fix rwalls all wall/gran model hertz tangential history mesh n_meshes 2 meshes right door
$insert
fix integr all nve/sphere
thermo_modify lost ignore norm no
thermo 10000
run $((steps_settle / 2))
$uninsert
run $((steps_settle - steps_settle / 2))
# the discharge: the door off, t = 0 now
unfix rwalls
unfix door
fix rwall all wall/gran model hertz tangential history mesh n_meshes 1 meshes right
fix outlet all mesh/surface file outlet.stl type 2
fix mf all massflow/mesh mesh outlet vec_side 1. 0. 0. count once delete_atoms yes
reset_timestep 0
variable t equal step*$dt
variable mo equal f_mf[1]
variable no equal f_mf[2]
variable na equal atoms
print "start \${na}"
fix out all print $every "\${t} \${mo} \${no}" file flow.txt screen no
run $steps_T
IN

cd "$dir"
if ! "$exe" -in in.thin -echo none -log log.liggghts >stdout.txt 2>&1; then
  echo "liggghts_thin_silo.sh: LIGGGHTS failed, see $dir/log.liggghts" >&2
  tail -5 stdout.txt >&2
  exit 3
fi
n0=$(awk '/^start /{print $2}' log.liggghts | tail -1)
if [ -z "$data" ] && [ "$n0" != "$N" ]; then
  echo "liggghts_thin_silo.sh: only $n0 of $N beads could be inserted" >&2
fi
loop=$(awk '/^Loop time of/{t=$4} END{print t}' log.liggghts)
awk -v skip="$skip" -v T="$T" -v n0="$n0" -v loop="$loop" -v dir="$dir" '
  $1 + 0 >= skip - 1e-9 && !have { t1 = $1; m1 = $2; have = 1 }
  { t2 = $1; m2 = $2; n2 = $3 }
  END {
    if (!have || t2 <= t1) { print "liggghts_thin_silo.sh: no flow record in " dir "/flow.txt" > "/dev/stderr"; exit 3 }
    printf "Q = %.6g kg/s over [%.3f, %.3f] s; %d beads at t = 0, %d out; discharge wall %.3f s (%s)\n",
           (m2 - m1) / (t2 - t1), t1, t2, n0, n2, loop, dir
  }' flow.txt
