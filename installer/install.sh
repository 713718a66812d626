#!/usr/bin/env bash
# Installs (or removes) the cubexr OpenXR API layer XR_APILAYER_CUBEXR_instrumented_cube where the
# Khronos loader looks for implicit layers: the library, its manifest filled with the library's
# absolute path, and (per user) a default configuration.
#
#   installer/install.sh [--user|--system] [--build-dir DIR] [--prefix P] [--uninstall] [--dry-run]
#
# Run from the repository it takes the files from a build directory (default build/release, the
# README's); run from an installed tree (<prefix>/share/cubexr/install.sh, written by
# `cmake --install` or the .deb) it takes them from that tree. Every file it writes is listed in
# an install record, so that --uninstall removes exactly those (never the user's configuration).
set -euo pipefail

readonly layer_name=XR_APILAYER_CUBEXR_instrumented_cube
readonly library_file=lib${layer_name}.so
readonly template_file=${layer_name}.json.in
readonly manifest_file=${layer_name}.json
readonly default_config_file=config-default.json
readonly record_file=install-record.txt
# Relative to an XDG data folder or a prefix's share/: where the loader looks for implicit layers.
readonly implicit_subdir=openxr/1/api_layers/implicit.d
readonly build_hint="cmake --preset release && cmake --build --preset release"

usage() {
  cat <<EOF
usage: install.sh [--user|--system] [--build-dir DIR] [--prefix P] [--uninstall] [--dry-run]

Installs the cubexr OpenXR API layer ($layer_name).

  --user           (default) for the current user:
                     library   \${XDG_DATA_HOME:-~/.local/share}/cubexr/lib/
                     manifest  \${XDG_DATA_HOME:-~/.local/share}/$implicit_subdir/
                     config    \${XDG_CONFIG_HOME:-~/.config}/cubexr/config.json (only if absent)
  --system         for every user (needs root unless P is writable):
                     library   P/lib/cubexr/
                     manifest  P/share/$implicit_subdir/
  --prefix P       the --system prefix (default /usr/local)
  --build-dir DIR  take the layer from this build directory (default: build/release of the
                   repository holding this script; not needed when run from an installed tree)
  --uninstall      remove what an earlier install put there (keeps the configuration)
  --dry-run        print what would be done, change nothing
  -h, --help       this text

The layer is implicit: applications get it while CUBEXR_LAYER_ENABLE=1 is set in their
environment, and never while CUBEXR_LAYER_DISABLE=1 is.
EOF
}

die() {
  echo "install.sh: error: $*" >&2
  exit 1
}

usage_error() {
  echo "install.sh: $*" >&2
  usage >&2
  exit 2
}

note() { echo "install.sh: $*"; }

# ---- options ----------------------------------------------------------------------------------
invocation="$0${*:+ $*}"
mode=
build_dir=
prefix=
uninstall=false
dry_run=false

set_mode() {
  [[ -z "$mode" || "$mode" == "$1" ]] || usage_error "--user and --system exclude each other"
  mode=$1
}

while [[ $# -gt 0 ]]; do
  case "$1" in
    --user) set_mode user ;;
    --system) set_mode system ;;
    --build-dir | --prefix)
      [[ $# -ge 2 && -n "$2" ]] || usage_error "$1 needs a value"
      if [[ "$1" == --build-dir ]]; then build_dir=$2; else prefix=$2; fi
      shift
      ;;
    --build-dir=*) build_dir=${1#*=} ;;
    --prefix=*) prefix=${1#*=} ;;
    --uninstall) uninstall=true ;;
    --dry-run) dry_run=true ;;
    -h | --help)
      usage
      exit 0
      ;;
    *) usage_error "unknown option: $1" ;;
  esac
  shift
done
mode=${mode:-user}
[[ -z "$prefix" || "$mode" == system ]] || usage_error "--prefix applies to --system only"

absolute() {
  # The absolute form of a path that may not exist yet (no symlinks resolved).
  if [[ "$1" == /* ]]; then printf '%s\n' "$1"; else printf '%s\n' "$PWD/$1"; fi
}

# ---- destinations -----------------------------------------------------------------------------
config_path=
if [[ "$mode" == user ]]; then
  if [[ -n "${XDG_DATA_HOME:-}" ]]; then
    data_home=$XDG_DATA_HOME
  else
    [[ -n "${HOME:-}" ]] || die "neither XDG_DATA_HOME nor HOME is set: cannot tell where the user's files go"
    data_home=$HOME/.local/share
  fi
  # The XDG specification ignores relative values; the loader would not find the manifest.
  [[ "$data_home" == /* ]] || die "XDG_DATA_HOME must be an absolute path (it is '$data_home')"
  if [[ -n "${XDG_CONFIG_HOME:-}" ]]; then
    config_home=$XDG_CONFIG_HOME
  else
    [[ -n "${HOME:-}" ]] || die "neither XDG_CONFIG_HOME nor HOME is set: cannot tell where the configuration goes"
    config_home=$HOME/.config
  fi
  [[ "$config_home" == /* ]] || die "XDG_CONFIG_HOME must be an absolute path (it is '$config_home')"
  state_dir=$data_home/cubexr
  lib_dir=$state_dir/lib
  manifest_dir=$data_home/$implicit_subdir
  config_path=$config_home/cubexr/config.json
else
  prefix=$(absolute "${prefix:-/usr/local}")
  prefix=${prefix%/}
  state_dir=$prefix/lib/cubexr
  lib_dir=$state_dir
  manifest_dir=$prefix/share/$implicit_subdir
fi
record=$state_dir/$record_file
dest_library=$lib_dir/$library_file
dest_manifest=$manifest_dir/$manifest_file

# ---- file operations (all changes go through these; --dry-run only prints) --------------------
declare -a recorded=()   # "file<TAB>path" / "dir<TAB>path", in the order they were created
declare -A previously=() # the record of an earlier install: still ours even if unchanged now
declare -A dry_made=()   # --dry-run: folders that "would" exist by now

record_entry() {
  local entry=$1$'\t'$2
  local e
  for e in "${recorded[@]}"; do [[ "$e" == "$entry" ]] && return 0; done
  recorded+=("$entry")
}

# Creates a folder and its missing parents, recording each one it creates (so that --uninstall
# removes them again when they are empty).
make_dir() {
  local dir=$1
  local -a missing=()
  while [[ ! -d "$dir" && -z "${dry_made["$dir"]:-}" ]]; do
    missing=("$dir" "${missing[@]}")
    dir=$(dirname "$dir")
  done
  local d
  for d in "${missing[@]}"; do
    if $dry_run; then
      note "would create $d/"
      dry_made["$d"]=1
    else
      mkdir "$d"
    fi
    record_entry dir "$d"
  done
}

# Puts content (from a file, or a string with -s) at dst through a temporary file and a rename:
# a running application that has the old library mapped keeps its copy intact.
put_file() {
  local how=$1 src=$2 dst=$3 mode=$4
  local tmp
  if [[ -e "$dst" ]]; then
    local same=false
    if [[ "$how" == -f ]]; then
      cmp -s "$src" "$dst" && same=true
    else
      cmp -s <(printf '%s' "$src") "$dst" && same=true
    fi
    if $same; then
      # Already there: ours only if an earlier run of this script put it there.
      if [[ -n "${previously["file"$'\t'"$dst"]:-}" ]]; then
        record_entry file "$dst"
        note "up to date: $dst"
      else
        note "already in place (not installed by this script, left alone): $dst"
      fi
      return 0
    fi
  fi
  make_dir "$(dirname "$dst")"
  if $dry_run; then
    note "would write $dst"
  else
    tmp=$(mktemp "$dst.XXXXXX")
    if [[ "$how" == -f ]]; then
      cp "$src" "$tmp"
    else
      printf '%s' "$src" >"$tmp"
    fi
    chmod "$mode" "$tmp"
    mv -f "$tmp" "$dst"
    note "installed $dst"
  fi
  record_entry file "$dst"
}

read_record() {
  [[ -f "$record" ]] || return 0
  local kind path
  while IFS=$'\t' read -r kind path; do
    [[ -n "$kind" && -n "$path" ]] || continue
    previously["$kind"$'\t'"$path"]=1
    recorded+=("$kind"$'\t'"$path")
  done <"$record"
}

write_record() {
  make_dir "$state_dir"
  if $dry_run; then
    note "would write the install record $record"
    return 0
  fi
  local tmp
  tmp=$(mktemp "$record.XXXXXX")
  {
    echo "# Written by cubexr installer/install.sh; read by install.sh --uninstall."
    printf '%s\n' "${recorded[@]}"
  } >"$tmp"
  chmod 0644 "$tmp"
  mv -f "$tmp" "$record"
}

# Folders the loader also reads implicit layer manifests from (besides our destination).
other_manifest_dirs() {
  local dirs=() d
  dirs+=("${XDG_CONFIG_HOME:-${HOME:-/nonexistent}/.config}")
  IFS=: read -r -a d <<<"${XDG_CONFIG_DIRS:-/etc/xdg}"
  dirs+=("${d[@]}" /etc)
  dirs+=("${XDG_DATA_HOME:-${HOME:-/nonexistent}/.local/share}")
  IFS=: read -r -a d <<<"${XDG_DATA_DIRS:-/usr/local/share:/usr/share}"
  dirs+=("${d[@]}")
  for d in "${dirs[@]}"; do
    [[ -n "$d" ]] && printf '%s\n' "$d/$implicit_subdir"
  done
}

# ---- permissions ------------------------------------------------------------------------------
# The nearest existing folder of each destination must be writable.
writable_target() {
  local dir=$1
  while [[ ! -d "$dir" ]]; do dir=$(dirname "$dir"); done
  [[ -w "$dir" ]]
}
check_writable() {
  local dir
  for dir in "$@"; do
    writable_target "$dir" && continue
    if [[ "$mode" == system ]]; then
      die "--system writes to $dir, which needs root: run 'sudo $invocation', or use --user"
    fi
    die "cannot write to $dir"
  done
}

# ---- uninstall --------------------------------------------------------------------------------
if $uninstall; then
  $dry_run || check_writable "$lib_dir" "$manifest_dir"
  read_record
  removed=0
  if [[ ${#recorded[@]} -gt 0 ]]; then
    # Files first, then the folders the install created, deepest first, when they are empty.
    for ((i = ${#recorded[@]} - 1; i >= 0; i--)); do
      kind=${recorded[i]%%$'\t'*}
      path=${recorded[i]#*$'\t'}
      [[ "$kind" == file && -e "$path" ]] || continue
      if $dry_run; then note "would remove $path"; else rm -f "$path" && note "removed $path"; fi
      removed=$((removed + 1))
    done
    if $dry_run; then note "would remove $record"; else rm -f "$record"; fi
    for ((i = ${#recorded[@]} - 1; i >= 0; i--)); do
      kind=${recorded[i]%%$'\t'*}
      path=${recorded[i]#*$'\t'}
      [[ "$kind" == dir && -d "$path" ]] || continue
      if $dry_run; then
        note "would remove $path/ if empty"
      elif rmdir "$path" 2>/dev/null; then
        note "removed $path/"
      fi
    done
  else
    # No record (an install by an older script, or by hand): only our two files, and the
    # manifest only if it points at our library there.
    if [[ -f "$dest_manifest" ]] && grep -qF "\"$dest_library\"" "$dest_manifest"; then
      if $dry_run; then note "would remove $dest_manifest"; else rm -f "$dest_manifest" && note "removed $dest_manifest"; fi
      removed=$((removed + 1))
    fi
    if [[ -f "$dest_library" ]]; then
      if $dry_run; then note "would remove $dest_library"; else rm -f "$dest_library" && note "removed $dest_library"; fi
      removed=$((removed + 1))
    fi
  fi
  if [[ $removed -eq 0 ]]; then
    note "nothing to uninstall: no cubexr layer installed by this script in the $mode locations ($dest_manifest); a packaged layer goes with its package (apt remove cubexr)"
  fi
  if [[ -n "$config_path" && -e "$config_path" ]]; then
    note "kept your configuration: $config_path (delete it by hand if you no longer want it)"
  fi
  exit 0
fi

# ---- sources ----------------------------------------------------------------------------------
script_dir=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd -P)

# The implementation_version the build gave the layer, from a manifest that build wrote.
version_from_manifest() {
  sed -n 's/.*"implementation_version"[[:space:]]*:[[:space:]]*"\([^"]*\)".*/\1/p' "$1" | head -n 1
}

src_library=
src_template=
src_config=
src_version=
already_registered=
if [[ -z "$build_dir" && -f "$script_dir/$template_file" ]]; then
  # An installed tree: <prefix>/share/cubexr/install.sh next to the template; the library in
  # <prefix>/<libdir>/cubexr/ (lib, lib64 or a multiarch lib/<triplet>).
  tree=$(dirname "$(dirname "$script_dir")")
  for candidate in "$tree"/lib*/cubexr/"$library_file" "$tree"/lib/*/cubexr/"$library_file"; do
    if [[ -f "$candidate" ]]; then
      src_library=$candidate
      break
    fi
  done
  [[ -n "$src_library" ]] || die "no $library_file under $tree/lib*/cubexr/: this installed tree is incomplete (reinstall it, or pass --build-dir DIR)"
  src_template=$script_dir/$template_file
  src_config=$script_dir/$default_config_file
  installed_manifest=$tree/share/$implicit_subdir/$manifest_file
  [[ -f "$installed_manifest" ]] || die "no $installed_manifest (the installed tree's manifest, which gives the layer's version): reinstall the tree"
  src_version=$(version_from_manifest "$installed_manifest")
  [[ -n "$src_version" ]] || die "no implementation_version in $installed_manifest"
  # A tree whose manifest the loader already reads (the .deb's /usr/share, or `cmake --install`
  # into ~/.local or /usr/local): another copy would make the loader load the layer twice.
  while IFS= read -r dir; do
    if [[ -d "$dir" && "$dir" -ef "$(dirname "$installed_manifest")" ]]; then
      already_registered=$installed_manifest
    fi
  done < <(other_manifest_dirs)
else
  if [[ -z "$build_dir" ]]; then
    [[ -f "$script_dir/../manifest/$template_file" ]] ||
      die "cannot tell where the layer is: run this script from the repository (installer/install.sh) or from an installed tree (<prefix>/share/cubexr/install.sh), or pass --build-dir DIR"
    build_dir=$script_dir/../build/release
  fi
  [[ -d "$build_dir" ]] || die "no build directory $build_dir: build it with: $build_hint (or pass --build-dir DIR)"
  build_dir=$(cd "$build_dir" && pwd -P)
  src_library=$build_dir/driver/$library_file
  [[ -f "$src_library" ]] || die "no layer library $src_library: build it with: $build_hint (or pass --build-dir DIR)"
  # The sources that build was configured from (the template and default configuration are
  # there), falling back to the repository holding this script.
  source_root=$(sed -n 's/^CMAKE_HOME_DIRECTORY:INTERNAL=//p' "$build_dir/CMakeCache.txt" 2>/dev/null || true)
  [[ -n "$source_root" && -d "$source_root" ]] || source_root=$script_dir/..
  src_template=$source_root/manifest/$template_file
  src_config=$source_root/manifest/$default_config_file
  build_manifest=$build_dir/driver/manifest/explicit.d/$manifest_file
  [[ -f "$build_manifest" ]] || die "no $build_manifest (written when the build is configured, it gives the layer's version): configure the build with: $build_hint"
  src_version=$(version_from_manifest "$build_manifest")
  [[ -n "$src_version" ]] || die "no implementation_version in $build_manifest"
fi
[[ -f "$src_template" ]] || die "no manifest template $src_template"

$dry_run || check_writable "$lib_dir" "$manifest_dir"

# ---- install ----------------------------------------------------------------------------------
read_record

install_layer() {
  put_file -f "$src_library" "$dest_library" 0644

  # The manifest: the template with the installed library's absolute path (JSON-escaped) and the
  # build's implementation version. Quoted replacements: '&' stays literal (bash 5.2).
  local json_path manifest
  json_path=${dest_library//\\/\\\\}
  json_path=${json_path//\"/\\\"}
  manifest=$(<"$src_template")
  manifest=${manifest//@CUBEXR_LAYER_LIBRARY_PATH@/"$json_path"}
  manifest=${manifest//@CUBEXR_LAYER_IMPLEMENTATION_VERSION@/"$src_version"}
  if [[ "$manifest" =~ @[A-Z_]+@ ]]; then
    die "the manifest template $src_template has a placeholder this script does not fill: ${BASH_REMATCH[0]}"
  fi
  put_file -s "$manifest"$'\n' "$dest_manifest" 0644

  write_record
}

if [[ -n "$already_registered" ]]; then
  note "the layer is already registered by the installed tree ($already_registered): no second copy installed (pass --build-dir DIR to install a build's copy instead)"
else
  install_layer
fi

if [[ "$mode" == user ]]; then
  if [[ -e "$config_path" ]]; then
    note "kept the existing configuration: $config_path"
  elif [[ ! -f "$src_config" ]]; then
    note "no default configuration ($src_config) in this tree: skipped; the layer passes everything through until $config_path exists"
  elif $dry_run; then
    note "would copy the default configuration to $config_path"
  else
    mkdir -p "$(dirname "$config_path")"
    cp "$src_config" "$config_path"
    chmod 0644 "$config_path"
    note "default configuration: $config_path (edit it: device, camera, hand)"
  fi
else
  if [[ -f "$src_config" ]]; then
    note "each user's configuration goes to \${XDG_CONFIG_HOME:-~/.config}/cubexr/config.json (a default: $src_config)"
  fi
  case ":${XDG_DATA_DIRS:-/usr/local/share:/usr/share}:" in
    *":$prefix/share:"* | *":$prefix/share/:"*) ;;
    *) note "warning: $prefix/share is not among the loader's data folders (XDG_DATA_DIRS): add it there, or it will not find the layer" ;;
  esac
fi

# The loader lists, and loads, the same layer once per manifest it finds.
if [[ -z "$already_registered" ]]; then
  while IFS= read -r dir; do
    [[ "$dir/$manifest_file" -ef "$dest_manifest" ]] && continue
    if [[ -f "$dir/$manifest_file" ]]; then
      note "warning: another manifest of this layer is at $dir/$manifest_file: the loader would load the layer twice; remove one of them (install.sh --uninstall with its options, or the package: apt remove cubexr)"
    fi
  done < <(other_manifest_dirs)
fi

if $dry_run; then
  note "dry run: nothing was changed"
else
  note "done: $layer_name ($dest_manifest). OpenXR applications load it while CUBEXR_LAYER_ENABLE=1 is set; remove it with: $0 --uninstall${mode:+ --$mode}${prefix:+ --prefix $prefix}"
fi
