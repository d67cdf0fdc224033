#!/usr/bin/env python3
"""Interim trial of FCPCodebase's player 9 alone on a server (issue 16's `spark-agent trial` is not built yet).

Usage: FCP_DIR=/path/to/FCPCodebase FCP_PYTHON=/path/to/venv/bin/python \
       scripts/fcp-trial.py SERVER_EXE SEED SECONDS

Starts SERVER_EXE --sync --seed SEED on agent port 3110 / monitor port 3210, runs
`Run_Player.py -u 9 -P 0 -D 0`, sets PlayOn after 100 monitor messages (BeforeKickOff does not advance the
clock) and prints the goal times (seconds after PlayOn) and the self-collision fouls the monitor stream reports,
over SECONDS of game time. Server log: /tmp/trial_srv_SEED.log.
"""
import socket, struct, subprocess, sys, time, re, os
server_cmd, seed, secs = sys.argv[1], sys.argv[2], float(sys.argv[3])
ap, mp = 3110, 3210
srv = subprocess.Popen(server_cmd.split() + ["--agent-port", str(ap), "--server-port", str(mp), "--sync", "--seed", seed],
                       stdout=subprocess.DEVNULL, stderr=open(f"/tmp/trial_srv_{seed}.log", "w"))
time.sleep(1.0)
agent = subprocess.Popen([os.environ.get("FCP_PYTHON", "python3"), "Run_Player.py", "-i", "127.0.0.1", "-p", str(ap), "-m", str(mp), "-u", "9", "-t", "FCPortugal", "-P", "0", "-D", "0"],
                         cwd=os.environ["FCP_DIR"], stdout=subprocess.DEVNULL, stderr=open(f"/tmp/trial_fcp_{seed}.log", "w"))
m = socket.create_connection(("127.0.0.1", mp))
buf = b""
def recv_msg():
    global buf
    while len(buf) < 4:
        d = m.recv(65536)
        if not d: raise SystemExit("monitor closed")
        buf += d
    n = struct.unpack(">I", buf[:4])[0]
    while len(buf) < 4 + n:
        d = m.recv(1 << 20)
        if not d: raise SystemExit("monitor closed")
        buf += d
    msg = buf[4:4 + n]; buf = buf[4 + n:]
    return msg.decode("latin1")
def send(s):
    b = s.encode(); m.sendall(struct.pack(">I", len(b)) + b)
count = 0; playon = False; last_mode = None; goals = []; fouls = 0; t = 0; wall0 = time.time(); start_t = None
while True:
    msg = recv_msg(); count += 1
    tm = re.search(r"\(time ([\d.]+)\)", msg)
    if tm: t = float(tm.group(1))
    for f in re.finditer(r"\(foul \d+ (\d+) (\d+) (\d+)\)", msg):
        if f.group(1) == "7": fouls += 1
    pm = re.search(r"\(play_mode (\d+)\)", msg)
    # play_mode 13/14 is Goal_Left/Goal_Right; a goal is the change into one of them.
    if pm and pm.group(1) in ("13", "14") and last_mode != pm.group(1) and start_t is not None:
        goals.append(round(t - start_t, 2))
    if pm: last_mode = pm.group(1)
    if not playon and count > 100:
        send("(playMode PlayOn)"); playon = True; start_t = t
    if start_t is not None and t - start_t >= secs: break
print(f"seed={seed} goals_at={goals} selfcollision_fouls={fouls} wall={time.time()-wall0:.1f}s game={t:.1f}")
agent.kill(); srv.kill()
