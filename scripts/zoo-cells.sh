# Sourced by the evaluation scripts: the parts they run over and the cell of each.
# Needs $root (the project) and $bin (binpick). Sets $zoo (every zoo family), $ycb_parts (the
# YCB meshes, when ../shared/data is present) and defines cell_for PART SEED DIR [SENSOR], which
# writes the cell of PART to DIR/cells/PART_SEED[_SENSOR].yaml and puts its path in $cell: the
# default cell with the zoo part's dimensions drawn from SEED, or the large bin with a YCB mesh
# and its convex decomposition; with a SENSOR other than kinect, the sensor block is that
# profile (sensor.model) at the cell's sensor pose. CELL (default: default) names the cell in
# data/cells/ the zoo parts' cells start from: its robot, gripper, bin and sensor.
zoo=$("$bin" parts --help | sed -nE 's/.*--name TEXT:\{([^}]*)\}.*/\1/p' | tr ',' ' ')
ycb="$(dirname "$root")/shared/data/objects/ycb"
declare -A ycb_mesh=([mustard_bottle]=YcbMustardBottle [tomato_soup_can]=YcbTomatoSoupCan)
# The scanned can is not round within the 1 % detect_symmetries() asks for, so its group is
# given as BOP gives it for YCB-V's can: any turn about its axis, and the half turn end over end.
declare -A ycb_symmetries=([tomato_soup_can]="\n  symmetries: {continuous: [{axis: [0, 0, 1], offset: [0.004719, 0.007551, -0.0073155]}], discrete: [[1, 0, 0, 0, 0, -1, 0, 0.015102, 0, 0, -1, -0.014631, 0, 0, 0, 1]]}")
ycb_parts=""
[[ -d "$ycb" ]] && ycb_parts="${!ycb_mesh[*]}"

cell_for() {  # part seed dir [sensor]
  local part=$1 seed=$2 dir=$3 sensor=${4:-kinect}
  local base=${CELL:-default} prefix=""
  [[ $base != default ]] && prefix="${base}_"
  cell="$dir/cells/$prefix${part}_$seed.yaml"; [[ $sensor != kinect ]] && cell="$dir/cells/$prefix${part}_${seed}_$sensor.yaml"
  mkdir -p "$dir/cells"
  if [[ -n ${ycb_mesh[$part]:-} ]]; then
    local mesh="$ycb/${ycb_mesh[$part]}"
    sed -E -e "s#^  part: .*#  mesh: $mesh/textured_simple_reoriented.obj\n  collision_mesh: $mesh/collision_vhacd.obj${ycb_symmetries[$part]:-}#" \
      -e "s#\.\./#$root/data/#" "$root/data/cells/large_bin.yaml" >"$cell"
  else
    sed -E -e "s/^  part: .*/  part: $part\n  seed: $seed/" -e "s#\.\./#$root/data/#" "$root/data/cells/$base.yaml" >"$cell"
  fi
  if [[ $sensor != kinect ]]; then  # the sensor block: the profile at the cell's pose
    awk -v model="$sensor" '/^sensor:/ { print; print "  model: " model; skip = 1; next }
      skip && /^  pose:/ { print; next } skip && /^[^ #]/ { skip = 0 } !skip { print }' "$cell" >"$cell.tmp" && mv "$cell.tmp" "$cell"
  fi
}
