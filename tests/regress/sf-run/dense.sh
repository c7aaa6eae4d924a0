# A dense (phi = 0.64) sheared configuration with the full model stays finite
# with bounded overlap for a few thousand steps.
set -e
sf-init -n 250 -p 0.64 -s 4 -q > init.sf
sf-run -q -n 3000 -e 1000 "$SF_TOP/pipelines/scenes/shear.scene" < init.sf > out.sf
[ "$(grep -ac '^step ' out.sf)" -eq 3 ]
ov=$(grep -a '^sf.run.max_overlap ' out.sf | tail -1 | cut -d' ' -f2)
awk -v o="$ov" 'BEGIN { exit !(o < 0.05) }' || { echo "max overlap $ov"; exit 1; }
echo ok
