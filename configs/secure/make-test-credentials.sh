#!/usr/bin/env bash
# Makes TEST credentials for mapalign's DDS Security (README "Security"): an identity CA and a
# permissions CA (self-signed, prime256v1), one identity (certificate + key) per node kind and
# client, and the governance and permissions documents signed by the permissions CA.
#
#   configs/secure/make-test-credentials.sh OUT_DIR [--sros2] [--days N]
#
# OUT_DIR/<role>/ for every role below holds what one process of that role needs (the layout
# of an SROS 2 enclave):
#   identity_ca.cert.pem  permissions_ca.cert.pem  governance.p7s
#   cert.pem  key.pem  permissions.p7s
# Give a process the directory with `--secure OUT_DIR` (it picks OUT_DIR/<its role>) or
# `--secure OUT_DIR/<role>`. OUT_DIR/intruder/ is an identity from ANOTHER identity CA (with
# valid client permissions): the tests check that it is rejected. The CA keys stay in
# OUT_DIR/ca/ (never copy them to the hosts).
#
# --sros2 signs governance-sros2.xml instead (the robots' rt/* topics protected too) and adds a
# `robot` identity. Certificates start a day in the past (clocks differ between hosts) and
# last --days (default 365). These are test keys: for real deployments see the README.
set -euo pipefail

usage() {
  echo "usage: $0 OUT_DIR [--sros2] [--days N]" >&2
  exit 2
}
[[ $# -ge 1 ]] || usage
out="$1"
shift
sros2=0
days=365
while [[ $# -gt 0 ]]; do
  case "$1" in
    --sros2) sros2=1 ;;
    --days)
      [[ $# -ge 2 && "$2" =~ ^[0-9]+$ ]] || usage
      days="$2"
      shift
      ;;
    *) usage ;;
  esac
  shift
done
command -v openssl > /dev/null || {
  echo "$0: openssl not found (Debian: apt-get install openssl)" >&2
  exit 3
}
here="$(cd "$(dirname "$0")" && pwd)"
mkdir -p "$out"
out="$(cd "$out" && pwd)"
ca="$out/ca"
mkdir -p "$ca"

roles=(coordinator interpreter hypothesizer scorer fleet client)
governance="$here/governance.xml"
if [[ $sros2 == 1 ]]; then
  roles+=(robot)
  governance="$here/governance-sros2.xml"
fi

start="$(date -u -d '1 day ago' +%Y%m%d%H%M%SZ)"
end="$(date -u -d "+$days days" +%Y%m%d%H%M%SZ)"
not_before="$(date -u -d '1 day ago' +%Y-%m-%dT%H:%M:%S)"
not_after="$(date -u -d "+$days days" +%Y-%m-%dT%H:%M:%S)"

# A minimal `openssl ca` setup per CA: it is the openssl command that takes a start date (the
# certificates are backdated).
ca_config() {  # NAME
  local dir="$ca/$1"
  mkdir -p "$dir/issued"
  : > "$dir/index.txt"
  [[ -f "$dir/serial" ]] || echo 1000 > "$dir/serial"
  cat > "$dir/openssl.cnf" << EOF
[ ca ]
default_ca = this_ca
[ this_ca ]
dir = $dir
database = $dir/index.txt
new_certs_dir = $dir/issued
serial = $dir/serial
default_md = sha256
policy = any_name
unique_subject = no
copy_extensions = none
[ any_name ]
countryName = optional
organizationName = optional
organizationalUnitName = optional
commonName = supplied
[ ca_ext ]
basicConstraints = critical, CA:true
keyUsage = critical, keyCertSign, cRLSign, digitalSignature
subjectKeyIdentifier = hash
[ leaf_ext ]
basicConstraints = critical, CA:false
keyUsage = critical, digitalSignature, keyAgreement
subjectKeyIdentifier = hash
authorityKeyIdentifier = keyid
EOF
}

new_key() {  # FILE
  openssl ecparam -name prime256v1 -genkey -noout 2> /dev/null |
    openssl pkcs8 -topk8 -nocrypt -out "$1"
  chmod 600 "$1"
}

make_ca() {  # NAME SUBJECT
  local dir="$ca/$1"
  ca_config "$1"
  new_key "$dir/key.pem"
  openssl req -new -key "$dir/key.pem" -subj "$2" -out "$dir/req.pem"
  openssl ca -batch -config "$dir/openssl.cnf" -selfsign -keyfile "$dir/key.pem" \
    -in "$dir/req.pem" -out "$dir/cert.pem" -startdate "$start" -enddate "$end" \
    -extensions ca_ext -preserveDN -notext 2> "$dir/ca.log" || {
    cat "$dir/ca.log" >&2
    exit 1
  }
}

issue() {  # CA_NAME SUBJECT KEY_OUT CERT_OUT
  local dir="$ca/$1"
  new_key "$3"
  openssl req -new -key "$3" -subj "$2" -out "$dir/req.pem"
  openssl ca -batch -config "$dir/openssl.cnf" -cert "$dir/cert.pem" -keyfile "$dir/key.pem" \
    -in "$dir/req.pem" -out "$4" -startdate "$start" -enddate "$end" -extensions leaf_ext \
    -preserveDN -notext 2> "$dir/ca.log" || {
    cat "$dir/ca.log" >&2
    exit 1
  }
}

sign() {  # IN_XML OUT_P7S: S/MIME, clear text, signed by the permissions CA
  openssl smime -sign -text -in "$1" -out "$2" -signer "$ca/permissions/cert.pem" \
    -inkey "$ca/permissions/key.pem"
}

make_ca identity "/C=SE/O=mapalign test/CN=mapalign test identity CA"
make_ca permissions "/C=SE/O=mapalign test/CN=mapalign test permissions CA"
make_ca other "/C=SE/O=somebody else/CN=another identity CA"
sign "$governance" "$ca/governance.p7s"

enclave() {  # ROLE DIR IDENTITY_CA TEMPLATE_ROLE
  local dir="$out/$2"
  mkdir -p "$dir"
  issue "$3" "/C=SE/O=mapalign test/CN=$2" "$dir/key.pem" "$dir/cert.pem"
  cp "$ca/$3/cert.pem" "$dir/identity_ca.cert.pem"
  cp "$ca/permissions/cert.pem" "$dir/permissions_ca.cert.pem"
  cp "$ca/governance.p7s" "$dir/governance.p7s"
  local subject
  subject="$(openssl x509 -in "$dir/cert.pem" -noout -subject -nameopt RFC2253 | sed 's/^subject=//')"
  sed -e "s|@SUBJECT@|$subject|" -e "s|@NOT_BEFORE@|$not_before|" -e "s|@NOT_AFTER@|$not_after|" \
    "$here/permissions/$4.xml" > "$dir/permissions.xml"
  sign "$dir/permissions.xml" "$dir/permissions.p7s"
}

for role in "${roles[@]}"; do
  enclave "$role" "$role" identity "$role"
done
# Signed by another CA, with client permissions from the right permissions CA: only the
# certificate chain is wrong.
enclave client intruder other client

echo "test credentials in $out: ${roles[*]} intruder (another CA); valid until $not_after UTC"
