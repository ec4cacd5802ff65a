# Source me (bash): `source env.sh` gives a shell where every node and console script of the
# workspace runs and is found the way `ros2 run` finds it. `make` builds what this needs first.
_cdpr_root="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")" && pwd)"
if [ ! -f "$_cdpr_root/install/setup.bash" ]; then
  echo "env.sh: the workspace is not built yet; run 'make build' in $_cdpr_root first" >&2
  return 1 2>/dev/null || exit 1
fi
# shellcheck disable=SC1091
source "$_cdpr_root/.venv/bin/activate"
_cdpr_venv="$(python -c 'import sys; print(sys.prefix)')"
# The wheels install share/<pkg> and the ament index under the venv prefix; put it on both paths
# before and after sourcing the overlay, which does not chain the venv (it has no local_setup.*).
export AMENT_PREFIX_PATH="${AMENT_PREFIX_PATH:+$AMENT_PREFIX_PATH:}$_cdpr_venv"
export CMAKE_PREFIX_PATH="${CMAKE_PREFIX_PATH:+$CMAKE_PREFIX_PATH:}$_cdpr_venv"
# shellcheck disable=SC1091
source "$_cdpr_root/install/setup.bash"
case ":$AMENT_PREFIX_PATH:" in
  *":$_cdpr_venv:"*) ;;
  *) export AMENT_PREFIX_PATH="$AMENT_PREFIX_PATH:$_cdpr_venv" ;;
esac
# Console scripts live in install/<pkg>/lib/<pkg> (where `ros2 run` looks): put them on PATH too.
for _cdpr_bin in "$_cdpr_root"/install/*/lib/*/; do
  case ":$PATH:" in *":${_cdpr_bin%/}:"*) ;; *) PATH="${_cdpr_bin%/}:$PATH" ;; esac
done
export PATH
export CDPR_WS="$_cdpr_root"
unset _cdpr_bin
unset _cdpr_root _cdpr_venv
