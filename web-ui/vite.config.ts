import { defineConfig } from 'vite';

// The dashboard is served by `grasplab serve` from the binary (src/http/web.rs): hashed assets under
// /assets/ get a long cache, index.html answers every other non-API path. `npm run dev` proxies the
// API to a running service. The paper's example documents are imported from ../examples (src/examples.ts).
export default defineConfig({
  base: '/',
  build: {
    outDir: 'dist',
    assetsDir: 'assets',
    sourcemap: false,
    chunkSizeWarningLimit: 1000,
  },
  server: {
    fs: { allow: ['..'] },
    proxy: {
      '/api': process.env.GRASPLAB_URL ?? 'http://127.0.0.1:8080',
    },
  },
});
