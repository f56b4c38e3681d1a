#!/bin/sh
# The link options `fms repl` and `fms serve` share (console::add_link_options): a malformed
# port or HOST:PORT, or a missing value, is a usage error (exit 2) that names the option and
# the bad text, before any key is read or any socket opened.
# usage: link_options_test.sh FMS
fms=$1
fail() { echo "FAIL: $*"; exit 1; }
expect() {  # message, then the command's arguments
  want=$1
  shift
  err=$("$fms" "$@" 2>&1 >/dev/null)
  rc=$?
  [ $rc -eq 2 ] || fail "fms $*: exit $rc, expected 2"
  echo "$err" | head -1 | grep -qF -- "$want" || fail "fms $*: said '$(echo "$err" | head -1)', expected '$want'"
}
expect "--port: '80x' is not a port number (0..65535)" serve --key /nonexistent --port 80x
expect "--port: '70000' is not a port number (0..65535)" serve --key /nonexistent --port 70000
expect "--port: '-1' is not a port number (0..65535)" serve --port -1 --key /nonexistent
expect "--key needs a value" serve --port 0 --key
expect "--connect: 'abc' is not a port (1..65535)" repl --connect 127.0.0.1:abc --key /nonexistent
expect "--connect: '0' is not a port (1..65535)" repl --connect 127.0.0.1:0 --key /nonexistent
expect "--connect: wants HOST:PORT, not 'localhost'" repl --connect localhost --key /nonexistent
expect "--connect needs a value" repl --key /nonexistent --connect
expect "--connect and --key go together" repl --connect 127.0.0.1:4000
expect "unknown option '--port'" repl --port 4000
expect "unknown option '--connect'" serve --key /nonexistent --connect 127.0.0.1:4000
echo "ok: link options"
