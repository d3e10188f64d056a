# Mounting into a Debian chroot and unmounting everything again, for scripts/make-chroot and
# scripts/test-chroot. Sourced, not run. Needs root.

chroot_mounts=()   # mount points, in the order they were mounted

# chroot_mount [--ro] SOURCE TARGET: bind SOURCE onto TARGET (created if missing).
chroot_mount() {
  local ro=0
  if [ "$1" = --ro ]; then ro=1; shift; fi
  mkdir -p "$2"
  mount --bind "$1" "$2"
  chroot_mounts+=("$2")
  # a read-only bind needs a second step (the first mount ignores "ro")
  if [ $ro = 1 ]; then mount -o remount,bind,ro "$2"; fi
}

# chroot_mount_fs TYPE TARGET: a fresh pseudo file system (proc, tmpfs) on TARGET.
chroot_mount_fs() {
  mkdir -p "$2"
  mount -t "$1" "$1" "$2"
  chroot_mounts+=("$2")
}

# Unmount in reverse order; a busy mount is detached lazily rather than left behind.
chroot_umount_all() {
  local i
  for ((i = ${#chroot_mounts[@]} - 1; i >= 0; i--)); do
    umount "${chroot_mounts[i]}" 2>/dev/null || umount -l "${chroot_mounts[i]}" \
      || echo "[chroot] could not unmount ${chroot_mounts[i]}" >&2
  done
  chroot_mounts=()
}

# The pseudo file systems that apt's maintainer scripts, Qt and multiprocessing need.
chroot_mount_system() {
  chroot_mount_fs proc "$1/proc"
  chroot_mount /sys "$1/sys"
  chroot_mount /dev "$1/dev"
  chroot_mount_fs tmpfs "$1/dev/shm"
}

chroot_require_root() {
  if [ "$(id -u)" -ne 0 ]; then
    echo "$1: needs root (debootstrap, mount and chroot do)" >&2
    exit 2
  fi
}
