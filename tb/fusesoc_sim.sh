#!/bin/sh
# Post-run hook of game.core's sim_<module> targets: run that module's cocotb testbench through the
# project's runner. FuseSoC sets FILES_ROOT to where the core's files are; the testbench needs the
# repository itself (tb/, the Makefile), so run fusesoc with --no-export.
module="$1"
if [ ! -f "$FILES_ROOT/Makefile" ] || [ ! -d "$FILES_ROOT/tb/$module" ]; then
    echo "sim_$module: run fusesoc with --no-export (the cocotb testbench lives in the repository)" >&2
    exit 2
fi
exec make -C "$FILES_ROOT" sim MODULE="$module" SIM="${SIM:-icarus}"
