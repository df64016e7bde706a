#!/usr/bin/env bash
# Runs the vcan suite (tests/vcan.rs) on a real SocketCAN vcan0 inside a QEMU guest that boots
# Debian's kernel under TCG, for hosts whose kernel has no CAN. It builds emu-brake and the suite
# on the host, packs them with busybox, the CAN modules, ip and can-utils into an initramfs,
# boots it, and brings back the guest's output, exit status and captures (then checks the
# captures with cantools on the host). Downloads are cached in .cache/vm (git ignores .cache).
#
# The guest runs with one vCPU and `-icount shift=0,sleep=off,align=off`: its clock follows the
# instructions it executes (1 ns each), not the host's wall clock, so a busy host slows the run
# down but cannot make the node in the guest late. What this proves and does not: docs/testing.md,
# "The vcan suite".
#
# Environment: EMU_BRAKE_VM_TIMEOUT (s, default 1500), EMU_BRAKE_VM_MODULES (a folder of the five
# .ko files, to use instead of the kernel package's), EMU_BRAKE_VM_HOGS (CPU hogs to run on the
# host while the guest runs, default 0: the suite must pass with them), EMU_BRAKE_VM_CPU (QEMU's
# CPU model: `max`, the default, has AES-NI, as a rig's x86 or ARMv8 CPU has its AES
# instructions; `qemu64` has none, and the MAC runs in software), EMU_BRAKE_VM_FILTER (a test
# name filter: only the suite's tests it matches run).
set -euo pipefail
cpu=${EMU_BRAKE_VM_CPU:-max}
cd "$(dirname "$0")/.."
top=$PWD
cache=.cache/vm
mkdir -p "$cache"
die() { echo "vm-test: $*" >&2; exit 1; }

# 1. Host tools (Debian packages).
need=()
command -v qemu-system-x86_64 >/dev/null || need+=(qemu-system-x86)
[ -x /bin/busybox ] && /bin/busybox --list 2>/dev/null | grep -qx base64 || need+=(busybox-static)
command -v cpio >/dev/null || need+=(cpio)
command -v candump >/dev/null || need+=(can-utils)
[ -x /usr/sbin/ip ] || [ -x /sbin/ip ] || need+=(iproute2)
if [ ${#need[@]} -gt 0 ]; then
  [ "$(id -u)" -eq 0 ] || die "missing ${need[*]}; install them (apt-get install ${need[*]}) or run as root"
  echo "vm-test: apt-get install ${need[*]}" >&2
  apt-get -o DPkg::Lock::Timeout=600 update -qq
  DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=600 install -y -qq "${need[@]}" >/dev/null || die "apt-get install ${need[*]} failed"
fi
ipbin=$(command -v ip)

# 2. The kernel: the version Debian's linux-image-amd64 depends on, unpacked, not installed.
pkg=$(apt-cache depends linux-image-amd64 2>/dev/null | awk '/Depends: linux-image-[0-9]/ {print $2; exit}')
if [ -z "$pkg" ]; then
  apt-get update -qq || true
  pkg=$(apt-cache depends linux-image-amd64 2>/dev/null | awk '/Depends: linux-image-[0-9]/ {print $2; exit}')
fi
[ -n "$pkg" ] || die "cannot tell which kernel linux-image-amd64 depends on (apt-cache depends linux-image-amd64)"
kver=${pkg#linux-image-}
kdir="$cache/$pkg"
if [ ! -f "$kdir/boot/vmlinuz-$kver" ]; then
  echo "vm-test: downloading $pkg" >&2
  rm -rf "$kdir" "$cache"/"$pkg"_*.deb
  (cd "$cache" && apt-get download "$pkg" 2>/dev/null) || die "apt-get download $pkg failed"
  dpkg -x "$cache"/"$pkg"_*.deb "$kdir" || die "cannot unpack $pkg"
fi
vmlinuz="$kdir/boot/vmlinuz-$kver"
[ -r "$vmlinuz" ] || die "no kernel at $vmlinuz"
mods=${EMU_BRAKE_VM_MODULES:-}
declare -A modpath
# can-bcm: python-can's periodic send (python-canopen's SYNC producer) needs it.
for m in can can-raw can-bcm can-dev vcan; do
  if [ -n "$mods" ]; then
    p="$mods/$m.ko"
  else
    p=$(find "$kdir/lib/modules/$kver" -name "$m.ko" | head -n1)
  fi
  [ -n "$p" ] && [ -f "$p" ] || die "CAN module $m.ko not found (looked in ${mods:-$kdir/lib/modules/$kver}): cannot make vcan0 in the guest"
  modpath[$m]=$p
done

# 3. Build on the host.
# EMU_BRAKE_VM_SUITE: the suite's executable, already built with target/release/emu-brake
# (scripts/test.sh builds them first, so that the guest starts while the rest builds).
if [ -n "${EMU_BRAKE_VM_SUITE:-}" ]; then
  suite=$EMU_BRAKE_VM_SUITE
  [ -x target/release/emu-brake ] || die "EMU_BRAKE_VM_SUITE is set but target/release/emu-brake is not built"
else
  echo "vm-test: building emu-brake and the vcan suite" >&2
  cargo build --release --locked -q
  suite=$(scripts/vcan-suite-path.sh)
fi
[ -x "$suite" ] || die "the vcan suite did not build"
emu="$top/target/release/emu-brake"

# 4. The initramfs: every program at its host path, with the libraries ldd names.
root="$cache/root"
rm -rf "$root"
mkdir -p "$root"/{bin,sbin,proc,sys,dev,tmp,out,lib/can}
cp /bin/busybox "$root/bin/busybox"
copy() {
  local f=$1
  mkdir -p "$root$(dirname "$f")"
  cp -L "$f" "$root$f"
  # A module with no library of its own (ldd: "statically linked") has nothing to add.
  { ldd "$f" 2>/dev/null || true; } | { grep -o '/[^ ]*' || true; } | while read -r lib; do
    [ -f "$lib" ] || continue
    mkdir -p "$root$(dirname "$lib")"
    [ -e "$root$lib" ] || cp -L "$lib" "$root$lib"
  done
}
for p in "$ipbin" "$(command -v candump)" "$(command -v cansend)" "$(command -v canplayer)" "$(command -v cangen)" \
         "$(command -v canbusload)" "$emu" "$suite"; do
  copy "$p"
done
mkdir -p "$root$top/scripts"
cp scripts/scenario-4n-7n-eb.log scripts/scenario-*.toml "$root$top/scripts/"
for m in can can-raw can-bcm can-dev vcan; do cp "${modpath[$m]}" "$root/lib/can/$m.ko"; done
# Python for the suite's pytest (python-canopen as the rig's master): Debian's interpreter with
# its standard library and the libraries of its modules, and the suite venv's site-packages
# (the folder: the venv's bin/python is a symlink). ../shared/notes/vcan-on-this-kernel.md.
py_env=""
if [ "${EMU_BRAKE_VM_BENCH:-}" != 1 ]; then
  venv_site=$(ls -d .cache/venv/lib/python3*/site-packages 2>/dev/null | head -n1)
  [ -n "$venv_site" ] || die "no .cache/venv (scripts/test.sh makes it from tests/python/requirements.txt)"
  pyver=$(basename "$(dirname "$venv_site")")
  pybin=/usr/bin/$pyver
  [ -x "$pybin" ] && [ -d "/usr/lib/$pyver" ] || die "the venv is $pyver, but $pybin or /usr/lib/$pyver is not here"
  copy "$pybin"
  mkdir -p "$root/usr/lib"
  cp -a "/usr/lib/$pyver" "$root/usr/lib/"
  for so in "/usr/lib/$pyver"/lib-dynload/*.so; do copy "$so"; done
  mkdir -p "$root/py" && cp -a "$venv_site" "$root/py/site-packages"
  mkdir -p "$root$top/tests/vcan/python"
  cp tests/vcan/python/*.py "$root$top/tests/vcan/python/"
  py_env="EMU_BRAKE_PYTHON=$pybin PYTHONHOME=/usr PYTHONPATH=/py/site-packages PYTHONDONTWRITEBYTECODE=1"
fi
# The guest's job: the vcan suite, or (EMU_BRAKE_VM_BENCH=1) the CPU-per-tick report's runs.
if [ "${EMU_BRAKE_VM_BENCH:-}" = 1 ]; then
  # Each build and wake path in turn, on the same guest: the default, `--phases aligned`, and
  # (EMU_BRAKE_VM_OLD=path) an earlier build's default, each run timed (user + sys) by busybox.
  v24=TMM+MMT+TMM+MMT+TMM+MMT+TMM+MMT
  # EMU_BRAKE_VM_VARIANTS: other runs of this build, as label:--option_value pairs, for
  # example "new: shared:--tick-source_shared" (an underscore is a space).
  variants=""
  for v in ${EMU_BRAKE_VM_VARIANTS:-new: aligned:--phases_aligned workers2:--workers_2}; do
    [[ "$v" =~ ^[a-z0-9]+:[-a-z0-9_]*$ ]] || die "EMU_BRAKE_VM_VARIANTS: '$v' is not label:--option_value"
    variants="$variants ${v%%:*}:$emu:${v#*:}"
  done
  if [ -n "${EMU_BRAKE_VM_OLD:-}" ]; then
    [ -x "$EMU_BRAKE_VM_OLD" ] || die "EMU_BRAKE_VM_OLD=$EMU_BRAKE_VM_OLD: expected an emu-brake binary"
    mkdir -p "$root/old" && cp "$EMU_BRAKE_VM_OLD" "$root/old/emu-brake"
    variants="$variants old:/old/emu-brake:"
  fi
  guest_job=""
  for v in $variants; do
    IFS=: read -r label bin extra <<< "$v"
    extra=${extra//_/ }
    for t in "paper:--preset paper-tm-mmt --level EB --v0 120" \
             "validation:--preset validation-4m4t --level 7N --v0 100" \
             "24cars:--preset paper-tm-mmt --consist $v24 --level EB --v0 120"; do
      name=${t%%:*}
      # A variant may name its own bus (the virtual bus on the guest's clock: the node's work
      # without the kernel's CAN stack).
      bus="--bus vcan0"
      [[ "$extra" == *--bus* ]] && bus=""
      guest_job+="/bin/busybox time -p -o /out/bench-$label-$name.time $bin run $bus ${t#*:} $extra --json > /out/bench-$label-$name.json && "
    done
  done
  guest_job+="true"
else
  guest_job="$py_env EMU_BRAKE_VCAN=vcan0 EMU_BRAKE_VCAN_OUT=/out EMU_BRAKE_VCAN_ICOUNT=1 RUST_BACKTRACE=1 $suite --ignored --test-threads=1 --nocapture ${EMU_BRAKE_VM_FILTER:-}"
fi
cat > "$root/init" <<INIT
#!/bin/busybox sh
/bin/busybox --install -s /bin
export PATH=/usr/bin:/usr/sbin:/bin:/sbin
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev
rc=0
for m in can can-raw can-bcm can-dev vcan; do
  insmod /lib/can/\$m.ko || { echo "EMU-VCAN-ERROR insmod \$m.ko failed"; rc=97; }
done
if [ \$rc -eq 0 ]; then
  $ipbin link add dev vcan0 type vcan && $ipbin link set vcan0 mtu 72 && $ipbin link set vcan0 up || { echo "EMU-VCAN-ERROR cannot create vcan0 with the CAN FD MTU"; rc=98; }
fi
if [ \$rc -eq 0 ]; then
  cd /tmp
  $guest_job
  rc=\$?
fi
echo
echo "EMU-VCAN-EXIT \$rc"
for f in /out/*; do
  [ -f "\$f" ] || continue
  echo "EMU-VCAN-FILE \$(basename "\$f")"
  gzip -c "\$f" | base64
  echo "EMU-VCAN-EOF"
done
echo "EMU-VCAN-DONE"
poweroff -f
INIT
chmod +x "$root/init"
(cd "$root" && find . | cpio -o -H newc --quiet | gzip -1) > "$cache/initrd.gz"
echo "vm-test: initramfs $(du -h "$cache/initrd.gz" | cut -f1), kernel $kver; booting under TCG" >&2

# 5. Boot, and bring back what the guest printed.
console="$cache/console.log"
hogs=${EMU_BRAKE_VM_HOGS:-0}
[[ "$hogs" =~ ^[0-9]+$ ]] || die "EMU_BRAKE_VM_HOGS=$hogs: expected a number of CPU hogs"
hog_pids=()
for _ in $(seq 1 "$hogs"); do
  sh -c 'while :; do :; done' &
  hog_pids+=($!)
done
trap '[ ${#hog_pids[@]} -eq 0 ] || kill "${hog_pids[@]}" 2>/dev/null' EXIT
[ "$hogs" -eq 0 ] || echo "vm-test: $hogs CPU hogs running on the host" >&2
start=$(date +%s)
timeout "${EMU_BRAKE_VM_TIMEOUT:-1500}" qemu-system-x86_64 -accel tcg -cpu "$cpu" -icount shift=0,sleep=off,align=off \
  -smp 1 -m 2048 -nographic -no-reboot \
  -kernel "$vmlinuz" -initrd "$cache/initrd.gz" -append "console=ttyS0 quiet panic=-1" \
  < /dev/null > "$console" 2>&1 || true
echo "vm-test: guest ran $(( $(date +%s) - start )) s (host wall time)" >&2
[ ${#hog_pids[@]} -eq 0 ] || kill "${hog_pids[@]}" 2>/dev/null || true
tr -d '\r' < "$console" | sed -n '/EMU-VCAN-EXIT/q;p' | grep -v '^\[' || true
grep -a 'EMU-VCAN-ERROR' "$console" | tr -d '\r' >&2 || true
code=$(tr -d '\r' < "$console" | awk '/^EMU-VCAN-EXIT/ {print $2}')
[ -n "$code" ] || die "the guest did not finish the suite (no EMU-VCAN-EXIT): see $console"
out="$cache/out"
rm -rf "$out" && mkdir -p "$out"
tr -d '\r' < "$console" | awk -v out="$out" '
  /^EMU-VCAN-FILE / { name = $2; file = out "/" name ".gz.b64"; next }
  /^EMU-VCAN-EOF/ { name = ""; next }
  name != "" { print > file }'
for b in "$out"/*.gz.b64; do
  [ -f "$b" ] || continue
  base64 -d "$b" | gunzip > "${b%.gz.b64}" && rm -f "$b"
done
[ "$code" -eq 0 ] || die "the guest's job failed (exit $code): see above and $console"
if [ "${EMU_BRAKE_VM_BENCH:-}" = 1 ]; then
  python3 - "$out" <<'PY'
import glob, json, os, sys
out = sys.argv[1]
print("| train (icount guest, vcan0, 10 ms tick) | build | wake p50 µs | wake p99 µs | missed | received | sent | CPU ms per node s | stop m | frames rejected |")
print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
labels = sorted({os.path.basename(p).split("-")[1] for p in glob.glob(f"{out}/bench-*.json")},
                key=lambda l: (l == "old", l != "new", l))
for name in ("paper", "validation", "24cars"):
    for label in labels:
        path = f"{out}/bench-{label}-{name}.json"
        if not os.path.exists(path):
            continue
        j = json.load(open(path))
        times = dict(l.split() for l in open(path[:-5] + ".time") if len(l.split()) == 2)
        cpu = float(times["user"]) + float(times["sys"])
        l, f = j["latency_us"], j["frames"]
        rejected = sum(j["e2e_rejections"].values())
        print(f"| {name} | {label} | {l['p50']:.0f} | {l['p99']:.0f} | {j['missed_ticks']} | {f['received']} | {f['sent']} | {cpu * 1000 / j['node_time_s']:.1f} | {j['stop_distance_m']:.1f} | {rejected} |")
PY
  exit 0
fi
if [ -n "${EMU_BRAKE_VM_FILTER:-}" ]; then
  echo "vm-test: the vcan suite's tests matching '$EMU_BRAKE_VM_FILTER' passed on vcan0 in the guest (kernel $kver); the captures' check is the whole suite's"
  exit 0
fi
scripts/check-capture.sh "$out"
echo "vm-test: the vcan suite passed on vcan0 in the guest (kernel $kver)"
