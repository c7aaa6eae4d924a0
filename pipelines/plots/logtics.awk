# logtics.awk -v lo=LO -v hi=HI -v ax=x|y: the gnuplot command that labels a
# log axis readably (see common.gp, logtics)
BEGIN {
    if (!(lo > 0) || !(hi > lo)) { printf "set %stics autofreq; set format %s \"%%g\"\n", ax, ax; exit }
    if (hi / lo >= 100) { printf "set %stics autofreq; set format %s \"10^{%%L}\"\n", ax, ax; exit }
    n = split(hi / lo >= 8 ? "1 2 5" : "1 1.5 2 3 5 7", m, " ")
    s = ""
    for (e = int(log(lo) / log(10)) - 1; e <= int(log(hi) / log(10)) + 1; e++)
        for (i = 1; i <= n; i++) {
            v = m[i] * 10 ^ e
            if (v >= lo && v <= hi) s = s (s == "" ? "" : ", ") sprintf("\"%g\" %g", v, v)
        }
    printf "set %stics (%s); set format %s \"%%g\"\n", ax, s, ax
}
