# pipelines/plots/common.gp — helpers shared by the figure scripts: read sf
# tables (tab-separated, column names on the first line, '#' headers, 'nan' =
# undefined; version-1 tables: a '# columns' line and '-') by column name.
set datafile separator "\t"
set datafile missing "-"
set datafile commentschars "#"
# col(FILE, NAME): 1-based index of column NAME (0 if absent)
col(f, name) = int(system(sprintf("awk -F'\t' 'NR==1 && !/^#/{for(i=1;i<=NF;i++) if($i==\"%s\"){print i; k=1; exit}} /^# columns/{for(i=2;i<=NF;i++) if($i==\"%s\"){print i-1; k=1; exit}} END{if(!k) print 0}' '%s'", name, name, f)))
# hdr(FILE, KEY): the value of the header line '# KEY VALUE'
hdr(f, key) = system(sprintf("awk '$1==\"#\" && $2==\"%s\" {print $3; exit}' '%s'", key, f))
# lawv(FILE, NAME): a parameter of an sf-law file ('NAME = VALUE +- SIGMA')
lawv(f, name) = real(system(sprintf("awk '$1==\"%s\" && $2==\"=\" {print $3; exit}' '%s'", name, f)))
# terminal: pngcairo if this gnuplot has it, else png (libgd)
if (strstrt(GPVAL_TERMINALS, "pngcairo") > 0) { set terminal pngcairo enhanced size W, H font "Sans,10" } else { set terminal png size W, H }
set output out
# hdrline(FILE, KEY): everything after '# KEY ' on that header line
hdrline(f, key) = system(sprintf("awk '$1==\"#\" && $2==\"%s\" {sub(/^# %s /, \"\"); print; exit}' '%s'", key, key, f))
# logtics(AXIS, LO, HI): a 'set AXIStics' command with readable labels on a
# log axis (logtics.awk): decades 10^k when the range spans two or more, else
# 1-2-5 (or finer) steps labelled plainly, so a narrow range never shows a
# single label. Use as: eval logtics("y", lo, hi)
plotsdir = system("dirname '" . ARG0 . "'")
logtics(ax, lo, hi) = system(sprintf("awk -v lo=%.10g -v hi=%.10g -v ax=%s -f '%s/logtics.awk'", lo, hi, ax, plotsdir))
