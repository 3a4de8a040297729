#!/usr/bin/env bash
# Vendor Leaflet (pinned) from the npm registry into the console's static files, with its
# licence beside it: the console's page needs no build step and no internet at run time.
# Run again only to change the pinned version (then commit what it wrote).
#   bash tools/vendor_leaflet.sh            # the pinned version below
set -euo pipefail
LEAFLET_VERSION="${LEAFLET_VERSION:-1.9.4}"
top=$(cd "$(dirname "$0")/.." && pwd)
dest="$top/src/morvarid_console/morvarid_console/static/vendor/leaflet"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
npm pack --silent "leaflet@${LEAFLET_VERSION}" >/dev/null
tar -xzf "leaflet-${LEAFLET_VERSION}.tgz"
rm -rf "$dest"
mkdir -p "$dest/images"
cp package/dist/leaflet.js package/dist/leaflet.css "$dest/"
cp package/dist/images/*.png "$dest/images/"
cp package/LICENSE "$dest/LICENSE"
sha=$(sha256sum "leaflet-${LEAFLET_VERSION}.tgz" | cut -d' ' -f1)
cat > "$dest/VERSION" <<TXT
leaflet ${LEAFLET_VERSION} from the npm registry (npm pack leaflet@${LEAFLET_VERSION})
tarball sha256 ${sha}
licence: BSD-2-Clause (LICENSE beside this file)
vendored by tools/vendor_leaflet.sh
TXT
echo "vendored leaflet ${LEAFLET_VERSION} into ${dest#$top/}"
