# Outputs to a device are written in place: -o /dev/null must never rename a
# regular file over /dev/null (as root that replaced the device, and every
# later '> /dev/null' on the machine wrote into a file).
set -e
[ -c /dev/null ] || { echo "/dev/null was already a regular file before this test (an older sf as root?)"; exit 77; }
sf-init -q -b 8,8,8 -p 0.3 -o /dev/null
sf-init -q -b 8,8,8 -p 0.3 -o i.sf
sf-bin -q -o /dev/null i.sf
sf-fit -q --law paper -o /dev/null
sf-predict -q --Ly 20 --least-squares -o /dev/null
[ -c /dev/null ] || { echo "/dev/null was replaced by a regular file"; exit 1; }
[ -z "$(ls -a /dev | grep '^\.null\.tmp')" ]
echo ok
