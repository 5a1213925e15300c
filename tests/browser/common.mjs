// What the browser tests share: their environment (TOUCHSHELLD, TOUCHSHELL_SOURCE_DIR,
// TOUCHSHELL_CHROMIUM), the instructor's password, and a free port for the daemon.
import net from 'node:net';

export const DAEMON = process.env.TOUCHSHELLD || '';
export const SOURCE = process.env.TOUCHSHELL_SOURCE_DIR || '';
export const CHROMIUM = process.env.TOUCHSHELL_CHROMIUM || '/usr/bin/chromium';
export const PASSWORD = 'correct horse battery';
export const SECOND = 1000;

export function freePort() {
  return new Promise((resolve, reject) => {
    const s = net.createServer();
    s.on('error', reject);
    s.listen(0, '127.0.0.1', () => {
      const { port } = s.address();
      s.close(() => resolve(port));
    });
  });
}
