// ESLint for the studio's page: plain ES modules in the browser, no build step.
import js from "@eslint/js";
import globals from "globals";

export default [
  js.configs.recommended,
  {
    files: ["src/phast/studio/static/js/**/*.js"],
    languageOptions: {
      ecmaVersion: 2024,
      sourceType: "module",
      globals: {...globals.browser},
    },
    rules: {
      "no-unused-vars": ["error", {args: "after-used", argsIgnorePattern: "^_"}],
      "prefer-const": "error",
      "no-var": "error",
      eqeqeq: ["error", "always"],
      curly: ["error", "multi-line"],
      "no-implicit-globals": "error",
    },
  },
];
