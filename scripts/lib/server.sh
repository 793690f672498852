# Sourced by the scripts that run a fovea-server of their own (demo.sh, figures.sh).
# start_server BUILD LOG [SERVER ARGS...]: starts it on a free port in the background and waits
# until it listens; sets server_pid and server_port. The caller kills it (trap).
start_server() {
    local build="$1" log="$2"
    shift 2
    local port_file
    port_file=$(mktemp)
    "$build/server/fovea-server" "$@" --port 0 --port-file "$port_file" 2> "$log" &
    server_pid=$!
    for _ in $(seq 1 600); do
        [ -s "$port_file" ] && break
        kill -0 "$server_pid" 2>/dev/null || { cat "$log" >&2; rm -f "$port_file"; return 1; }
        sleep 0.1
    done
    server_port=$(cat "$port_file")
    rm -f "$port_file"
    [ -n "$server_port" ] || { echo "fovea-server did not start listening; see $log" >&2; return 1; }
}
