// Decodes every event of an LCM log with the generated Java classes of rrr_msgs.jar, the way
// lcm-spy finds a type: by the 8-byte fingerprint at the start of each message. Prints a count
// per channel and exits 1 if any event does not decode.
import java.io.File;
import java.lang.reflect.Constructor;
import java.util.Enumeration;
import java.util.HashMap;
import java.util.Map;
import java.util.TreeMap;
import java.util.jar.JarEntry;
import java.util.jar.JarFile;

public class DecodeLog {
    public static void main(String[] args) throws Exception {
        if (args.length != 2) {
            System.err.println("usage: DecodeLog TYPES.jar LOG");
            System.exit(2);
        }
        Map<Long, Class<?>> byFingerprint = new HashMap<>();
        try (JarFile jar = new JarFile(args[0])) {
            for (Enumeration<JarEntry> e = jar.entries(); e.hasMoreElements();) {
                String name = e.nextElement().getName();
                if (!name.endsWith(".class") || name.contains("$")) continue;
                Class<?> c = Class.forName(name.replace('/', '.').replace(".class", ""));
                try {
                    long fp = c.getField("LCM_FINGERPRINT").getLong(null);
                    byFingerprint.put(fp, c);
                } catch (NoSuchFieldException ignored) {
                }
            }
        }
        lcm.logging.Log log = new lcm.logging.Log(args[1], "r");
        Map<String, Integer> counts = new TreeMap<>();
        int events = 0, failed = 0;
        while (true) {
            lcm.logging.Log.Event ev;
            try {
                ev = log.readNext();
            } catch (java.io.EOFException eof) {
                break;
            }
            // LCM's own start-up probe, not a message of the stage.
            if (ev.channel.equals("LCM_SELF_TEST")) continue;
            ++events;
            long fp = 0;
            for (int i = 0; i < 8 && i < ev.data.length; ++i) fp = (fp << 8) | (ev.data[i] & 0xff);
            Class<?> c = byFingerprint.get(fp);
            try {
                if (c == null) throw new Exception("no type with fingerprint " + Long.toHexString(fp));
                Constructor<?> k = c.getConstructor(byte[].class);
                k.newInstance((Object) ev.data);
                counts.merge(ev.channel + " " + c.getSimpleName(), 1, Integer::sum);
            } catch (Exception ex) {
                ++failed;
                if (failed <= 5) System.err.println("event " + events + " on " + ev.channel + ": " + ex);
            }
        }
        for (Map.Entry<String, Integer> e : counts.entrySet()) System.out.println(e.getKey() + " " + e.getValue());
        System.out.println(events + " events, " + failed + " undecodable");
        System.exit(failed == 0 && events > 0 ? 0 : 1);
    }
}
