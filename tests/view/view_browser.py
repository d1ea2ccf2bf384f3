#!/usr/bin/python3
"""The operator's page in Debian's headless Chromium (Selenium, chromium-driver) against the
simulated system: it shows the markers and every process's health; a move without the token is
refused; a move with it converges and its trace appears; Stop ends a move in flight. Screenshots
of each step go to SHOTS.
  view_browser.py BASE_URL TOKEN SHOTS PREVIEW
PREVIEW `synthetic` (view_test_bus's, marker 2 saturated) also checks the saturation marks.
PREVIEW `firmware`: the controller is the firmware under QEMU behind rrr-serial-bridge; the page
shows it the same way (its health with the serial link, the bridge's counters, the markers), a
move without the token is refused, and one with it is sent. Whether the firmware then serves it
is not checked: live under QEMU on a loaded machine it often does not (docs/core-and-firmware.md)."""
import json
import sys
import time
import urllib.request

from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By

base, token, shots, preview = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4]
failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what, flush=True)
    if not ok:
        failures.append(what)


def snapshot():
    with urllib.request.urlopen(base + "/snapshot.json", timeout=2) as r:
        return json.load(r)


def wait(cond, seconds, what):
    t0 = time.time()
    while time.time() - t0 < seconds:
        try:
            if cond():
                print(f"ok   {what} ({time.time() - t0:.1f} s)", flush=True)
                return True
        except Exception:  # an element not there yet
            pass
        time.sleep(0.2)
    check(False, f"{what} within {seconds} s")
    return False


def text(id_):
    return driver.find_element(By.ID, id_).text


def shot(name):
    driver.save_screenshot(f"{shots}/{name}.png")
    print(f"screenshot {shots}/{name}.png", flush=True)


def set_field(id_, value):
    e = driver.find_element(By.ID, id_)
    e.clear()
    e.send_keys(value)


opts = webdriver.ChromeOptions()
opts.binary_location = "/usr/bin/chromium"
for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1680,1050", "--disable-dev-shm-usage"):
    opts.add_argument(a)
driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=opts)
try:
    driver.get(f"{base}/#token={token}")
    # Watching: the markers on the frame and their crops, every process heard with its health.
    wait(lambda: text("feed") == "live", 10, "the live feed is up")
    wait(lambda: driver.execute_script(
        "const c=[...document.querySelectorAll('#crops canvas')]; return c.length==3 && c.every(e=>e.width==32)"), 10,
        "three marker crops shown at full resolution")
    if preview == "synthetic":
      wait(lambda: driver.execute_script("return +document.getElementById('crop2').dataset.clipped > 0 && "
                                       "document.getElementById('crop0').dataset.clipped === '0'"), 5,
         "the clipped pixels of the saturated marker (only) are marked")
      check("SATURATED" in text("crops"), "the saturated marker is said to be")
    else:
      check(all(f"marker {i}" in text("crops") for i in range(3)), "the crops name markers 0, 1, 2")
    controller = "rrr-serial-bridge" if preview == "firmware" else "rrr-controller"
    wait(lambda: all(p in text("procs") for p in ("rrr-stage", "rrr-vision", controller, "rrr-view")), 15,
         "the four processes in the health table")
    check("drives healthy" in text("procs") and "connected" in text("procs"), "their states shown")
    if preview == "firmware":
        wait(lambda: "link up" in text("procs"), 10, "the firmware's serial link shown up")
        check("bridge: CRC errors" in text("counters"), "the serial line's counters shown")
    check(driver.execute_script(
        "const g=document.getElementById('frame').getContext('2d');"
        "return g.getImageData(0,0,g.canvas.width,g.canvas.height).data.some(v=>v>200)"), "the frame is drawn")
    shot(f"01-watching-{preview}")

    # A move without the token: refused, counted, nothing sent.
    driver.execute_script("sessionStorage.clear()")
    set_field("token", "")
    before = snapshot()["server"]
    driver.find_element(By.ID, "move-btn").click()
    wait(lambda: "refused (401)" in text("answer"), 5, "a move without the token is refused on the page")
    time.sleep(0.5)  # the snapshot is made every 200 ms
    after = snapshot()["server"]
    check(after["refused_no_token"] == before["refused_no_token"] + 1 and after["moves_sent"] == before["moves_sent"],
          "counted as refused, no move sent")
    shot("02-refused-without-token")

    # With the token: the move converges and its trace appears.
    set_field("token", token)
    set_field("x_mm", "30")
    set_field("y_mm", "60")
    driver.find_element(By.CSS_SELECTOR, "#model option[value='modified-1']").click()
    if preview == "firmware":
        prev_request = (snapshot().get("status") or {}).get("request_id")
        # The page's move with the token goes out to the firmware (RRR_MOVE, counted as sent).
        # Whether the firmware then serves it is not checked here: live under QEMU on a loaded
        # machine the firmware refuses the vision's poses as stale and its statuses carry stamps
        # older than the request (docs/core-and-firmware.md: live moves under QEMU), which no page
        # can change. Its end, if any, is printed.
        sent_before = snapshot()["server"]["moves_sent"]
        driver.find_element(By.ID, "move-btn").click()
        wait(lambda: snapshot()["server"]["moves_sent"] == sent_before + 1, 5, "the move with the token is sent")
        time.sleep(3)
        st = snapshot()
        print(f"firmware: {text('answer')} / state {st['status']['state']}, reason {st['status']['reason']}, "
              f"request {st['status']['request_id']} (sent after {prev_request})", flush=True)
        shot("03-firmware-move-sent")
    else:
        driver.find_element(By.ID, "move-btn").click()
        wait(lambda: "converged" in text("answer"), 25, "the move with the token converged")
        st = snapshot()
        check(len(st["trace"]["points"]) >= 1 and text("trace-facts").startswith("request"),
              f"its trace appears ({len(st['trace']['points'])} evaluations)")
        check("converged" in text("stage-kv"), "the stage panel says converged")
        # The crops follow the markers to where the move took them: each shows its lit LED.
        wait(lambda: driver.execute_script(
            "const c=[...document.querySelectorAll('#crops canvas')]; return c.length>=3 && c.every(e=>e.width>0 && "
            "e.getContext('2d').getImageData(0,0,e.width,e.height).data.some(v=>v>100))"), 5,
            "after the move every crop shows its LED")
        time.sleep(0.5)
        shot("03-converged")

        # Stop in flight.
        set_field("x_mm", "-20")
        set_field("y_mm", "45")
        driver.find_element(By.ID, "move-btn").click()
        wait(lambda: snapshot()["status"]["state"] in ("moving", "settling", "measuring")
             and snapshot()["status"]["request_id"] != st["status"]["request_id"], 10, "the second move in flight")
        driver.find_element(By.ID, "stop-btn").click()
        wait(lambda: snapshot()["status"]["reason"] == "aborted", 5, "Stop ended the move (reason aborted)")
        wait(lambda: "stopped" in text("answer"), 5, "the page says stopped")
        shot("04-stopped")
finally:
    driver.quit()
print(f"view_browser: {len(failures)} failed" if failures else "view_browser: passed")
sys.exit(1 if failures else 0)
