#!/bin/sh
# pipelines/comparison.sh PRED.tsv... > comparison.tsv
# One row per prediction made with sf-predict --compare: the case, the law
# (fitted here or the paper's), the pressure it implies against the measured
# one, and the errors against the simulated profile on its blocks, with the
# targets of the loop (issue 16 item 7: rms phi <= 0.005, max phi <= 0.015,
# rms log10 J <= 0.1, mu within 10% (normalised rms), the bands holding the
# simulation in >= 90% of blocks) and which of them the case misses.
# Relative errors are (predicted - simulated)/simulated; nrms = rms of the
# difference / rms of the simulated values.
set -eu
printf 'case\tforcing\tLy\tphi_mean\tblock_width\tassign\tlaw\tLambda\tP_predicted\tP_simulated\tP_rel_err\t'
printf 'phi_rms\tphi_max\tlog10_J_rms\tlog10_J_max\tJ_rel_rms\tmu_nrms\tmu_rel_rms\tTheta_nrms\tTheta_rel_rms\tu_nrms\t'
printf 'phi_in_band\tphi_in_band_with_err\ttargets\n'
printf '# sf-table 2\n# kind comparison\n'
printf '# units\t-\t-\ta\t-\ta\t-\t-\t-\teta/time\teta/time\t-\t-\t-\t-\t-\t-\t-\t-\t-\t-\t-\t-\t-\t-\n'
printf '# targets phi_rms <= 0.005, phi_max <= 0.015, log10_J_rms <= 0.1, mu_nrms <= 0.1, phi_in_band >= 0.9\n'
for f in "$@"; do
    prof=$(awk '$1 == "#" && $2 == "compare" {print $3; exit}' "$f")
    assign=$( [ -n "$prof" ] && [ -f "$prof" ] && awk '$1 == "#" && $2 == "assign" {print $3; exit}' "$prof" || true)
    awk -v case="$(basename "$f" .tsv | sed 's/^pred-//')" -v assign="${assign:-centre}" '
    function num(s) { return s == "" ? "nan" : s }
    $1 == "#" && $2 == "forcing" {forcing = $3}
    $1 == "#" && $2 == "Ly" {Ly = $3}
    $1 == "#" && $2 == "phi_mean" {pm = $3}
    $1 == "#" && $2 == "Lambda" {L = $3}
    $1 == "#" && $2 == "law_source" {src = $0; sub(/^# law_source /, "", src)}
    $1 == "#" && $2 == "law" {law = $3}
    $1 == "#" && $2 == "compare_block_width" {w = $3}
    $1 == "#" && $2 == "compare_P_predicted" {Pp = $3}
    $1 == "#" && $2 == "compare_P_measured" {Pm = $3}
    $1 == "#" && $2 ~ /^compare_[A-Za-z0-9_]+$/ {
        k = substr($2, 9)
        for (i = 3; i < NF; i++) v[k, $i] = $(i + 1)
        if ($3 ~ /^[0-9.eE+-]+$/) v[k, "value"] = $3
        if ($4 == "(with") {ve = $0; sub(/.*: /, "", ve); sub(/\)$/, "", ve); v[k, "with_err"] = ve}
    }
    END {
        Pr = (Pp != "" && Pm != "" && Pm != "nan" && Pp != "nan") ? sprintf("%.6g", Pp / Pm - 1) : "nan"
        miss = ""
        if (!(v["phi", "rms"] <= 0.005)) miss = miss ",phi_rms"
        if (!(v["phi", "max"] <= 0.015)) miss = miss ",phi_max"
        if (!(v["log10_J", "rms"] <= 0.1)) miss = miss ",log10_J_rms"
        if (!(v["mu", "nrms"] <= 0.1)) miss = miss ",mu_nrms"
        if (v["phi_in_band", "value"] == "" || !(v["phi_in_band", "value"] >= 0.9)) miss = miss ",phi_in_band"
        printf "%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t", case, forcing, Ly, pm, w, assign, (src != "" ? src : law), L, num(Pp), num(Pm), Pr
        printf "%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t", num(v["phi", "rms"]), num(v["phi", "max"]), num(v["log10_J", "rms"]), num(v["log10_J", "max"]), \
            num(v["J_relative", "rms"]), num(v["mu", "nrms"]), num(v["mu_relative", "rms"]), num(v["Theta", "nrms"]), num(v["Theta_relative", "rms"]), num(v["u", "nrms"])
        printf "%s\t%s\t%s\n", num(v["phi_in_band", "value"]), num(v["phi_in_band", "with_err"]), miss == "" ? "met" : "missed:" substr(miss, 2)
    }' "$f"
done
