# Adds Gaussian noise to the theta and w_tip columns of a `flexarm-sim run` CSV (identification
# studies, docs/identification.md): sigma = level * RMS of the column over rows 1.. (row 0, the
# known initial state, is kept). Usage:
#   awk -F, -v level=0.01 -v seed=1 -f tools/add_noise.awk run.csv run.csv > noisy.csv
# (the file is read twice: the first pass computes the RMS).
BEGIN { OFS = ","; srand(seed); pi = 3.14159265358979323846 }
function gauss() { return sqrt(-2 * log(1 - rand())) * cos(2 * pi * rand()) }
FNR == 1 { for (i = 1; i <= NF; ++i) col[$i] = i; it = col["theta"]; iw = col["w_tip"]; pass++; if (pass == 2) print; next }
pass == 1 { if (FNR > 2) { st += $it * $it; sw += $iw * $iw; n++ } next }
FNR == 2 { sth = level * sqrt(st / n); swt = level * sqrt(sw / n); print; next }
{ $it = sprintf("%.17g", $it + sth * gauss()); $iw = sprintf("%.17g", $iw + swt * gauss()); print }
