# Shared by the scripts (sourced, not run).

# apt_install WHO PACKAGE...: installs the Debian packages as root, or says that WHO needs them.
apt_install() {
  local who=$1; shift
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "$@"
  else
    echo "$who: need $*: run as root on Debian, or install them" >&2
    exit 1
  fi
}
