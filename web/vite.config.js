// The viewer's build: one hashed JS and CSS bundle under dist/assets/, embedded into the
// armplan binary by src/routes/web.rs (through dist/embed.rs, written by scripts/embed.mjs).
import { defineConfig } from 'vite';

export default defineConfig({
  base: '/',
  build: {
    outDir: 'dist',
    assetsDir: 'assets',
    emptyOutDir: true,
    target: 'es2022',
    chunkSizeWarningLimit: 1000,
    modulePreload: { polyfill: false },
  },
  server: {
    // `npm run dev` against a running service (ARMPLAN_URL, default the serve default).
    fs: { allow: ['..'] },
    proxy: { '/v1': process.env.ARMPLAN_URL || 'http://127.0.0.1:8080' },
  },
});
